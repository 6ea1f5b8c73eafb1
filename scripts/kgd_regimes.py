#!/usr/bin/env python3
"""A KGD scene against its vertex solution as histories: half-length by broken bonds and by
open length, inlet opening w(0) and inlet net pressure p(0) over time on log-log axes with the
exact curve (kgd: the zero-toughness M-vertex; kgd-toughness, kgd-transition: the similarity
solution at the scene's toughness number, kgd_mk.kgd_mk), on
a series of grids and horizons (dx:m_r) and body sizes (the domain scaled about the crack's
mouth), with the errors at the end and the slope of each history over the run's second half,
and the effective toughness: the K whose similarity solution is as long as the run.

    python scripts/kgd_regimes.py kgd-toughness [-o pdflow-out/kgd-regimes] [--ranks 2]
        [--cases 0.01:2 0.005:2 0.01:3] [--scales 1 1.5] [--set KEY=VALUE ...]
        [--data CSV] [--figure PNG]

--set passes scene overrides to every run (e.g. flow.coupling_step=implicit); the runs'
folders then carry them in their names.

Finished runs are read again (same scene hash), killed ones continued from their checkpoint;
prints a Markdown table.
"""

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pdflow.scene import load_scene  # noqa: E402
from pdflow.verification import fracture  # noqa: E402
from pdflow.verification.runs import study_run  # noqa: E402

#: (label, history column, exact key, exponent of t of both vertices)
QUANTITIES = (("l (broken bonds)", "crack_length", "l", 2.0 / 3.0),
              ("l (open length)", "crack_open_length", "l_open", 2.0 / 3.0),
              ("w(0)", "crack_mouth_opening", "w0", 1.0 / 3.0),
              ("p(0)", "p_inlet", "p0", -1.0 / 3.0))


def overrides_of(scene, dx, m_r, scale):
    found = [f"grid.dx={dx}", f"grid.m_r={m_r}"]
    if scale != 1.0:
        dom, y = scene["domain"], scene["fracture"]["crack_path"]["y"]
        found += [f"domain.width={dom['width'] * scale:.6g}",
                  f"domain.height={dom['height'] * scale:.6g}"]
        shifted = y * scale - y
        found += [f"fracture.crack_path.y={y * scale:.6g}",
                  f"fracture.initial_crack.y={scene['fracture']['initial_crack']['y'] * scale:.6g}"]
        for k, source in enumerate(scene["flow"]["sources"]):
            found.append(f"flow.sources.{k}.at=[{source['at'][0]:.6g}, "
                         f"{source['at'][1] + shifted:.6g}]")
        for k, probe in enumerate(scene["probes"]):
            found.append(f"probes.{k}.at=[{probe['at'][0]:.6g}, {probe['at'][1] + shifted:.6g}]")
    return found


def run_case(name, outdir, dx, m_r, scale, ranks, extra=()):
    overrides = overrides_of(load_scene(name), dx, m_r, scale) + list(extra)
    scene = load_scene(name, overrides)
    out = outdir / f"{name}-dx{dx:.4g}-m{m_r:g}" if scale == 1.0 else \
        outdir / f"{name}-dx{dx:.4g}-m{m_r:g}-body{scale:g}"
    if extra:
        out = out.with_name(out.name + "-" + "-".join(
            o.rsplit(".", 1)[-1].replace("=", "-") for o in extra))
    run = study_run(out, name, overrides, ranks)
    if run.returncode != 0:
        raise SystemExit(f"{out}: {run.exit_text()}")
    return run, scene, scale


def histories(run, scene):
    """The run's history and the vertex's at the same times, from when the vertex's crack
    is longer than the initial one (both vertices grow as t^(2/3))."""
    h = run.history()
    t = np.asarray(h["time"])
    _, solve = fracture.kgd_vertex(scene)
    end = solve(scene, t[-1], scene["grid"]["dx"])["l"]
    start = t[-1] * (fracture.initial_half_length(scene) / end) ** 1.5
    keep = t > start
    exact = kgd_exact_series(scene, t[keep])
    return t[keep], {column: np.asarray(h[column])[keep] for _, column, _, _ in QUANTITIES} | {
        "volume_crack": np.asarray(h["volume_crack"])[keep],
        "volume_injected": np.asarray(h["volume_injected"])[keep]}, exact


def kgd_exact_series(scene, times):
    _, solve = fracture.kgd_vertex(scene)
    dx = scene["grid"]["dx"]
    found = [solve(scene, s, dx) for s in times]
    return {key: np.array([f[key] for f in found]) for _, _, key, _ in QUANTITIES}


def slope(t, values):
    """d log(values) / d log(t) fitted over the run's second half (NaN if not positive)."""
    half = t >= 0.5 * t[-1]
    v = values[half]
    if v.size < 3 or np.any(v <= 0.0):
        return float("nan")
    return float(np.polyfit(np.log(t[half]), np.log(v), 1)[0])


def profile_error(scene, t, x, w):
    """Relative L2 difference of the opening from the exact one over the exact crack."""
    exact_w = np.asarray(fracture.kgd_exact_opening(scene, x, t), dtype=float)
    inside = exact_w > 0.0
    return float(np.sqrt(np.sum((w[inside] - exact_w[inside]) ** 2)
                         / np.sum(exact_w[inside] ** 2)))


def measure(run, scene, scale):
    t, h, exact = histories(run, scene)
    row = {"dx": scene["grid"]["dx"], "m_r": scene["grid"]["m_r"], "scale": scale,
           "wall_time": run.summary()["wall_time"],
           "crack_to_injected": float(h["volume_crack"][-1] / h["volume_injected"][-1])}
    half = t >= 0.5 * t[-1]
    for _, column, key, _ in QUANTITIES:
        row[f"{key}_error"] = float(h[column][-1] / exact[key][-1] - 1.0)
        row[f"{key}_mean_error"] = float(np.mean(h[column][half] / exact[key][half]) - 1.0)
        row[f"{key}_slope"] = slope(t, h[column])
    row["toughness_factor"] = fracture.kgd_effective_toughness(scene, 1.0 + row["l_mean_error"])
    profile = fracture.crack_opening_profile(run, scene,
                                             scene["fracture"]["crack_path"]["y"])
    row["profile_error"] = profile_error(scene, *profile)
    return row, (t, h, exact, profile)


def table(name, rows):
    vertex, _ = fracture.kgd_vertex(load_scene(name))
    heads = ["dx [m]", "m_r", "body"] + [f"{label}: end / mean error, slope"
                                         for label, _, _, _ in QUANTITIES] + \
        ["w(x) L2 error", "crack/injected", "K_eff / K", "wall [s]"]
    lines = [f"{name} against the {vertex}: the error at the end time, the mean of "
             "run / exact - 1 over the run's second half, and the slope of the history "
             "there (exact: 2/3, 2/3, 1/3, -1/3); K_eff / K: the toughness number whose "
             "solution is as long as the run's mean length, over the scene's; w(x): the "
             "opening at the last output time against the exact one, relative L2", "",
             "| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for r in rows:
        cells = [f"{r['dx']:.4g}", f"{r['m_r']:g}", f"x{r['scale']:g}"] + \
            [f"{100 * r[key + '_error']:+.1f} / {100 * r[key + '_mean_error']:+.1f} %, "
             f"{r[key + '_slope']:.3f}"
             for _, _, key, _ in QUANTITIES] + \
            [f"{100 * r['profile_error']:.1f} %", f"{r['crack_to_injected']:.4f}",
             f"{r['toughness_factor']:.3f}",
             f"{r['wall_time']:.0f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_data(path, rows):
    path.parent.mkdir(parents=True, exist_ok=True)
    fields = list(rows[0])
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        for r in rows:
            writer.writerow({k: f"{v:.6g}" for k, v in r.items()})


def draw(path, name, series):
    from pdflow.analysis import plots
    plt = plots.plt
    vertex, _ = fracture.kgd_vertex(load_scene(name))
    fig, axes = plt.subplots(1, 5, figsize=(20, 3.8))
    for (row, (t, h, exact, (t_w, x, w))) in series:
        label = f"dx = {1e3 * row['dx']:g} mm, m_r = {row['m_r']:g}" + \
            (f", body x{row['scale']:g}" if row["scale"] != 1.0 else "")
        for ax, (_, column, key, _) in zip(axes, QUANTITIES):
            positive = h[column] > 0.0
            ax.loglog(t[positive], h[column][positive], lw=1,
                      label=f"{label} (slope {row[key + '_slope']:.2f})")
        axes[4].plot(x, w, marker=".", lw=1,
                     label=f"{label} (L2 {100 * row['profile_error']:.0f} %)")
    t, _, exact, (t_w, x, _) = series[-1][1]
    fine = np.linspace(0.0, 1.3 * float(np.max(exact["l"])), 400)
    axes[4].plot(fine, fracture.kgd_exact_opening(load_scene(name), fine, t_w), "k--", lw=1,
                 label=vertex)
    axes[4].set_xlim(0.0, fine[-1])
    axes[4].set_title(f"opening at t = {1e3 * t_w:.3g} ms")
    axes[4].set_xlabel("x [m]")
    axes[4].set_ylabel("w [m]")
    axes[4].grid(alpha=0.3)
    axes[4].legend(fontsize="xx-small")
    for ax, (label, _, key, power) in zip(axes, QUANTITIES):
        ax.loglog(t, np.abs(exact[key]), "k--", lw=1, label=f"{vertex} (slope {power:.2f})")
        ax.set_title(label)
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize="xx-small")
    axes[0].set_ylabel("[m]")
    axes[3].set_ylabel("[Pa]")
    fig.suptitle(f"{name}: histories against the {vertex}")
    plots.save(fig, path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", choices=sorted(fracture.KGD_VERTICES))
    parser.add_argument("-o", "--output", default="pdflow-out/kgd-regimes")
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--cases", nargs="+", default=["0.01:2", "0.005:2"], metavar="DX:M_R")
    parser.add_argument("--scales", type=float, nargs="+", default=[1.0],
                        help="body sizes (the domain scaled, the crack and source moved)")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="a scene override for every run")
    parser.add_argument("--data", default=None)
    parser.add_argument("--figure", default=None)
    args = parser.parse_args()
    outdir = Path(args.output)
    outdir.mkdir(parents=True, exist_ok=True)
    series = []
    for scale in args.scales:
        for case in args.cases:
            dx, m_r = (float(v) for v in case.split(":"))
            series.append(measure(*run_case(args.scene, outdir, dx, m_r, scale, args.ranks,
                                            args.overrides)))
    rows = [row for row, _ in series]
    print(table(args.scene, rows))
    if args.data:
        write_data(Path(args.data), rows)
    if args.figure:
        draw(Path(args.figure), args.scene, series)
    return 0


if __name__ == "__main__":
    sys.exit(main())
