#!/usr/bin/env python3
"""Fracture verification: the built-in sneddon, griffith, griffith-tension and kgd scenes at three grid sizes
against their exact solutions (pdflow.verification.fracture), kgd under both fracture
volume couplings, and the fracture energy forerunning-dry dissipates per unit of new crack
against G_c. One table (Markdown and CSV), figures, and error against run time.

    python scripts/verify_fracture.py [-o pdflow-out/verify-fracture] [--quick] [--ranks 2]
                                      [--only sneddon griffith griffith-tension kgd]

--quick runs the coarsest grid only. A run whose summary.json says it finished, for the same
resolved scene, is read again instead of repeated (delete its folder to redo it); one killed
after a checkpoint is continued.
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

GRIDS = {"sneddon": (0.01, 0.005, 0.0025), "griffith": (0.01, 0.005, 0.0025),
         "griffith-tension": (0.01, 0.005, 0.0025),
         "kgd": (0.01, 0.005, 0.0025), "forerunning-dry": (0.005, 0.0025)}
MODELS = {"sneddon": (None,), "griffith": (None,), "griffith-tension": (None,), "kgd": ("conserved", "paper"),
          "forerunning-dry": (None,)}
#: (dx, m_r) besides the grids' m_r = 2: an m_r-convergence at delta / a = 0.4 (delta = 2 cm),
#: and under remote tension m_r = 4 at delta / a = 0.2 too
M_STUDY = {"griffith": ((0.02 / 3.0, 3.0), (0.005, 4.0)),
           "griffith-tension": ((0.02 / 3.0, 3.0), (0.005, 4.0), (0.0025, 4.0))}
#: the paper's model sends the kgd crack through the body: its two coarser grids suffice
SKIP = {("kgd", "paper", 0.0025)}
#: what a scene needs besides its grid: forerunning-dry's energies
EXTRA = {"forerunning-dry": ["output.energy=true"]}
COLUMNS = ("scene", "quantity", "exact", "pdflow", "error", "dx", "m_r", "wall_time")


def cases(name, quick):
    """(model, dx, m_r) of each run of a scene: its grids at the scene's m_r, then its
    m_r-study; m_r None keeps the scene's."""
    grids = GRIDS[name][:1] if quick else GRIDS[name]
    found = [(model, dx, None) for model in MODELS[name] for dx in grids
             if (name, model, dx) not in SKIP]
    return found + ([] if quick else [(None, dx, m) for dx, m in M_STUDY.get(name, ())])


def overrides_of(name, dx, model, m_r=None):
    found = [f"grid.dx={dx}"] + EXTRA.get(name, [])
    if model is not None:
        found.append(f"fracture.volume_coupling={model}")
    if model == "paper":
        # Eq. 2.2.3's reading runs under the paper's own step (the implicit one refuses it)
        found.append("flow.coupling_step=staggered")
    if m_r is not None:
        found.append(f"grid.m_r={m_r}")
    return found


def run_case(outdir, name, dx, model, ranks, m_r=None):
    """(run, resolved scene) of one scene at one dx (and m_r), run or read again."""
    overrides = overrides_of(name, dx, model, m_r)
    scene = load_scene(name, overrides)
    out = outdir / (f"{name}-{model or 'default'}-dx{dx:g}" + (f"-m{m_r:g}" if m_r else ""))
    run = study_run(out, name, overrides, ranks)
    if run.returncode not in (0, 3):
        raise RuntimeError(f"{run.command}: {run.exit_text()}")
    return run, scene


def unstable_rows(run, scene, name):
    """A run that stopped unstable (exit 3): one row saying so, with its failure."""
    failure = run.failure() or {}
    model = scene["fracture"]["volume_coupling"] if name == "kgd" else None
    return [{"scene": scene["name"] + (f" ({model})" if model else ""),
             "quantity": f"stopped unstable at t = {failure.get('time', float('nan')):.3g} s "
                         f"({failure.get('field', '?')})", "exact": float("nan"),
             "pdflow": float("nan"), "error": float("nan"), "dx": scene["grid"]["dx"],
             "m_r": scene["grid"]["m_r"], "wall_time": run.wall}]


def table(rows):
    lines = ["| scene | quantity | exact | pdflow | error | dx [m] | m_r | wall time [s] |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['scene']} | {r['quantity']} | {r['exact']:.4g} | "
                     f"{r['pdflow']:.4g} | {100 * r['error']:+.2f} % | {r['dx']:.4g} | "
                     f"{r['m_r']:g} | {r['wall_time']:.0f} |")
    return "\n".join(lines)


def plot_sneddon(path, runs):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from pdflow.analysis import fracture_exact as exact
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for run, scene in runs:
        dx = scene["grid"]["dx"]
        y = scene["fracture"]["initial_crack"]["y"]
        _, x, w = fracture.crack_opening_profile(run, scene, y)
        ax.plot(x, w, marker=".", lw=1, label=f"pdflow, dx = {dx * 1e3:g} mm")
    a = scene["fracture"]["initial_crack"]["to"]
    p = fracture.face_pressure(scene, scene["time"]["t_end"])
    x = np.linspace(0.0, a, 400)
    ax.plot(x, exact.sneddon_opening(x, a, p, fracture.plane_strain_modulus(scene)), "k--",
            label="Sneddon")
    ax.set_xlim(0.0, 1.6 * a)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("opening w [m]")
    ax.set_title("sneddon: opening profile")
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_kgd(path, runs):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    for run, scene in runs:
        h = run.history()
        label = f"{scene['fracture']['volume_coupling']}, dx = {scene['grid']['dx'] * 1e3:g} mm"
        t = h["time"]
        for ax, column in zip(axes, ("crack_length", "crack_mouth_opening", "p_inlet")):
            ax.plot(t, h[column], lw=1, label=label)
    t = np.linspace(t[-1] / 50, t[-1], 200)
    exact = [fracture.kgd_exact(scene, s, scene["grid"]["dx"]) for s in t]
    for ax, key, name in zip(axes, ("l", "w0", "p0"),
                             ("half-length l [m]", "inlet opening w(0) [m]",
                              "inlet net pressure p(0) [Pa]")):
        ax.plot(t, [e[key] for e in exact], "k--", label="zero-toughness similarity")
        ax.set_xlabel("time [s]")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize="x-small")
    axes[1].set_yscale("log")       # the paper model's openings are centimetres, the exact tens of um
    axes[2].set_ylim(0.0, 3.0 * exact[-1]["p0"])
    fig.suptitle("kgd: pdflow against the viscosity-dominated KGD solution")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_griffith(path, runs):
    """Load over its LEFM value at the first broken bond and at a horizon's growth: against
    delta / a at m_r = 2 and 4, and against m_r at delta = 2 cm."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (by_delta, by_m) = plt.subplots(1, 2, figsize=(14, 4))
    series = {}
    for run, scene in runs:
        grid = scene["grid"]
        ratio = grid["dx"] * grid["m_r"] / fracture.initial_half_length(scene)
        for r in fracture.measure_griffith(run, scene):
            series.setdefault((scene["name"], r["quantity"]), []).append(
                (ratio, grid["m_r"], r["pdflow"] / r["exact"]))
    colours = plt.get_cmap("tab10").colors
    for k, ((name, quantity), points) in enumerate(sorted(series.items())):
        style = dict(marker="os^v"[k % 4], color=colours[k % len(colours)],
                     ls="-" if "growth" in quantity else ":")
        for m_r, fill in ((2.0, "full"), (4.0, "none")):
            grids = sorted(p for p in points if p[1] == m_r)
            by_delta.plot([p[0] for p in grids], [p[2] for p in grids], fillstyle=fill,
                          label=f"{name}: {quantity}, m_r = {m_r:g}", **style)
        study = sorted((p for p in points if abs(p[0] - 0.4) < 1e-6), key=lambda p: p[1])
        by_m.plot([p[1] for p in study], [p[2] for p in study], **style)
    for ax in (by_delta, by_m):
        ax.axhline(1.0, color="k", lw=0.8)
        ax.axhspan(0.85, 1.15, color="0.9", zorder=0)
        ax.set_ylabel("pdflow / LEFM")
        ax.grid(alpha=0.3)
    by_delta.set_xscale("log")
    by_delta.set_xlabel("delta / a (filled: m_r = 2, open: m_r = 4)")
    by_m.set_xlabel("m_r (delta / a = 0.4)")
    fig.suptitle("griffith: the load at the first broken bond and at a horizon's growth")
    fig.tight_layout(rect=(0.0, 0.0, 0.74, 1.0))
    fig.legend(*by_delta.get_legend_handles_labels(), loc="center right", fontsize="x-small")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_error_vs_time(path, rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 4.5))
    series = {}
    for r in rows:
        # the paper model does not converge to the exact one; the m_r-study is not a dx series
        if "(paper)" not in r["scene"] and r["m_r"] == 2.0:
            series.setdefault(f"{r['scene']}: {r['quantity']}", []).append(r)
    colours = plt.get_cmap("tab10").colors
    for k, (label, points) in enumerate(series.items()):
        points = sorted(points, key=lambda r: r["wall_time"])
        ax.loglog([r["wall_time"] for r in points], [abs(r["error"]) for r in points],
                  marker="osd^v<>"[k % 7], color=colours[k % len(colours)], label=label)
    ax.set_xlabel("wall time [s] (2 ranks)")
    ax.set_ylabel("|relative error|")
    ax.legend(fontsize="x-small", loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="pdflow-out/verify-fracture")
    parser.add_argument("--quick", action="store_true", help="the coarsest grid only")
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--only", nargs="*", default=list(GRIDS))
    args = parser.parse_args()
    outdir = Path(args.output)
    outdir.mkdir(parents=True, exist_ok=True)
    rows, by_scene = [], {}
    for name in args.only:
        for model, dx, m_r in cases(name, args.quick):
            run, scene = run_case(outdir, name, dx, model, args.ranks, m_r)
            if run.returncode == 3:
                found = unstable_rows(run, scene, name)
            else:
                found = fracture.MEASURES[name](run, scene)
                by_scene.setdefault(name, []).append((run, scene))
            rows += found
            for r in found:
                print(f"{r['scene']:>16s} dx {dx:<7.4g} m_r {r['m_r']:g} {r['quantity']:<24s} "
                      f"exact {r['exact']:.4g} pdflow {r['pdflow']:.4g} "
                      f"({100 * r['error']:+.2f} %) {r['wall_time']:.0f} s", flush=True)
    text = table(rows)
    (outdir / "verify_fracture.md").write_text(text + "\n")
    with open(outdir / "verify_fracture.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    if "sneddon" in by_scene:
        plot_sneddon(outdir / "sneddon_profile.png", by_scene["sneddon"])
    griffith = by_scene.get("griffith", []) + by_scene.get("griffith-tension", [])
    if griffith:
        plot_griffith(outdir / "griffith_loads.png", griffith)
    if "kgd" in by_scene:
        plot_kgd(outdir / "kgd_history.png", by_scene["kgd"])
    plot_error_vs_time(outdir / "fracture_error_vs_runtime.png", rows)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
