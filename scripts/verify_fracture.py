#!/usr/bin/env python3
"""Fracture verification: the built-in sneddon, griffith and kgd scenes at three grid sizes
against their exact solutions (pdflow.verification.fracture), kgd under both fracture
volume couplings, and the fracture energy forerunning-dry dissipates per unit of new crack
against G_c. One table (Markdown and CSV), figures, and error against run time.

    python scripts/verify_fracture.py [-o pdflow-out/verify-fracture] [--quick] [--ranks 2]
                                      [--only sneddon griffith kgd]

--quick runs the coarsest grid only. A run whose summary.json says it finished, for the same
resolved scene, is read again instead of repeated (delete its folder to redo it).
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
from pdflow.verification.runs import finished_run, run_pdflow  # noqa: E402

GRIDS = {"sneddon": (0.01, 0.005, 0.0025), "griffith": (0.01, 0.005, 0.0025),
         "kgd": (0.01, 0.005, 0.0025), "forerunning-dry": (0.005, 0.0025)}
MODELS = {"sneddon": (None,), "griffith": (None,), "kgd": ("conserved", "paper"),
          "forerunning-dry": (None,)}
#: the paper's model sends the kgd crack through the body: its two coarser grids suffice
SKIP = {("kgd", "paper", 0.0025)}
#: what a scene needs besides its grid: forerunning-dry's energies
EXTRA = {"forerunning-dry": ["output.energy=true"]}
COLUMNS = ("scene", "quantity", "exact", "pdflow", "error", "dx", "wall_time")


def overrides_of(name, dx, model):
    found = [f"grid.dx={dx}"] + EXTRA.get(name, [])
    if model is not None:
        found.append(f"fracture.volume_coupling={model}")
    return found


def run_case(outdir, name, dx, model, ranks):
    """(run, resolved scene) of one scene at one dx, run or read again."""
    overrides = overrides_of(name, dx, model)
    scene = load_scene(name, overrides)
    out = outdir / f"{name}-{model or 'default'}-dx{dx:g}"
    found = finished_run(out, scene)
    if found is not None:
        return found, scene
    run = run_pdflow(out, name, overrides, timeout=24 * 3600, ranks=ranks)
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
             "wall_time": run.wall}]


def table(rows):
    lines = ["| scene | quantity | exact | pdflow | error | dx [m] | wall time [s] |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['scene']} | {r['quantity']} | {r['exact']:.4g} | "
                     f"{r['pdflow']:.4g} | {100 * r['error']:+.2f} % | {r['dx']:g} | "
                     f"{r['wall_time']:.0f} |")
    return "\n".join(lines)


def plot_sneddon(path, runs):
    import matplotlib
    matplotlib.use("Agg")
    import h5py
    import matplotlib.pyplot as plt
    from pdflow.analysis import fracture_exact as exact
    from pdflow.io.fields import read_field
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for run, scene in runs:
        dx = scene["grid"]["dx"]
        with h5py.File(run.out / "fields.h5", "r") as f:
            last = len(f["times"][()]) - 1
        u = read_field(run.out / "fields.h5", "displacement", last)
        below = int(np.floor(scene["fracture"]["initial_crack"]["y"] / dx - 0.5))
        w = np.maximum(u[below + 1, :, 1] - u[below, :, 1], 0.0)
        x = (np.arange(w.size) + 0.5) * dx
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


def plot_error_vs_time(path, rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 4.5))
    series = {}
    for r in rows:
        if "(paper)" not in r["scene"]:     # the paper model does not converge to the exact one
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
        grids = GRIDS[name][:1] if args.quick else GRIDS[name]
        for model in MODELS[name]:
            for dx in grids:
                if (name, model, dx) in SKIP:
                    continue
                run, scene = run_case(outdir, name, dx, model, args.ranks)
                if run.returncode == 3:
                    found = unstable_rows(run, scene, name)
                else:
                    found = fracture.MEASURES[name](run, scene)
                    by_scene.setdefault(name, []).append((run, scene))
                rows += found
                for r in found:
                    print(f"{r['scene']:>16s} dx {dx:<7g} {r['quantity']:<24s} exact "
                          f"{r['exact']:.4g} pdflow {r['pdflow']:.4g} ({100 * r['error']:+.2f} %)"
                          f" {r['wall_time']:.0f} s", flush=True)
    text = table(rows)
    (outdir / "verify_fracture.md").write_text(text + "\n")
    with open(outdir / "verify_fracture.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    if "sneddon" in by_scene:
        plot_sneddon(outdir / "sneddon_profile.png", by_scene["sneddon"])
    if "kgd" in by_scene:
        plot_kgd(outdir / "kgd_history.png", by_scene["kgd"])
    plot_error_vs_time(outdir / "fracture_error_vs_runtime.png", rows)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
