#!/usr/bin/env python3
"""Leak-off of a KGD crack into a permeable rock against Carter's one-dimensional law: the
kgd-leakoff scene on a series of grids (and permeabilities), the run's rock fluid s_r int p
over Carter's sum for the run's own crack history and face pressure (output.leak_off), as
histories and at the end, with the ratio extrapolated to dx -> 0 from the three finest grids.

    python scripts/leak_off.py [-o pdflow-out/leak-off] [--ranks 2] [--scene kgd-leakoff]
        [--runs 3e-15:0.01 3e-15:0.005 3e-15:0.0025 3e-14:0.01 3e-14:0.005]
        [--data docs/data/leak_off.csv] [--figure docs/figures/leak_off.png]

With ``--scene kgd-leakoff-poroelastic`` the rock deforms (alpha = 0.8): Carter's estimate is
the uniaxial-strain one, and the table adds the run over a rigid skeleton's estimate.

Each run is K:DX, a permeability [m^2] and a grid [m]; the default's second rock has ten
times the permeability, a diffusion length of about 0.4 times the crack: beyond Carter.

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

from pdflow.io import read_run  # noqa: E402
from pdflow.verification.runs import study_run  # noqa: E402

SCENE = "kgd-leakoff"
#: the history's ratio is also reported at these times [s]
TIMES = (3.0e-3, 6.0e-3, 1.2e-2)


def run_case(outdir, name, dx, k, ranks):
    overrides = [f"grid.dx={dx}", f"flow.permeability={k}"]
    prefix = "" if name == SCENE else f"{name}-"
    out = outdir / f"{prefix}dx{dx:.4g}-k{k:.3g}"
    run = study_run(out, name, overrides, ranks)
    if run.returncode != 0:
        raise SystemExit(f"{out}: {run.exit_text()}")
    return out, run.wall


def measure(out, seconds):
    run = read_run(out)
    h, leak = run.history, run.summary["results"]["leak_off"]
    t = np.asarray(h["time"])
    leaked, carter = np.asarray(h["volume_leaked"]), np.asarray(h["volume_leaked_carter"])
    ratio = np.divide(leaked, carter, out=np.full_like(leaked, np.nan), where=carter > 0)
    at = {when: float(np.interp(when, t, ratio)) for when in TIMES}
    return {"dx": run.scene["grid"]["dx"], "permeability": run.scene["flow"]["permeability"],
            "leaked": leak["leaked"], "carter": leak["carter"],
            "ratio": leak["leaked_over_carter"], "leaked_over_injected":
                leak["leaked_over_injected"],
            "diffusion_over_crack": leak["diffusion_over_crack"],
            "diffusion_over_dx": leak["diffusion_length"] / run.scene["grid"]["dx"],
            "crack_length": float(h["crack_length"][-1]),
            "crack_to_injected": run.summary["results"]["fluid_volume"]["crack_to_injected"],
            "wall_time": seconds, "at": at, "history": (t, ratio),
            "diffusivity": leak["diffusion_length"] ** 2 / t[-1],
            "ratio_rigid": leak.get("leaked_over_carter_rigid")}


def extrapolated(rows):
    """The end ratio at dx -> 0 from the two finest grids, taking the error first order in
    dx / sqrt(c t) (the nodes beside the crack put its pressure a half cell into the rock at
    once: an excess leak of about S p dx / 2 per face); None with fewer than two grids."""
    rows = sorted(rows, key=lambda r: r["dx"])[:2]
    if len(rows) < 2:
        return None
    fine, coarse = rows
    ratio = coarse["diffusion_over_dx"] / fine["diffusion_over_dx"]    # 1/2 for halved dx
    return (fine["ratio"] - ratio * coarse["ratio"]) / (1.0 - ratio)


def table(rows):
    heads = ["k [m^2]", "dx [m]", "sqrt(c t)/dx", "sqrt(c t)/crack", "leaked/injected",
             "crack/injected"] + [f"run/Carter at {1e3 * t:g} ms" for t in TIMES]
    rigid = any(r["ratio_rigid"] is not None for r in rows)
    heads += ["run/rigid Carter at the end"] * rigid + ["wall [s]"]
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for r in rows:
        cells = [f"{r['permeability']:.3g}", f"{r['dx']:.4g}", f"{r['diffusion_over_dx']:.2f}",
                 f"{r['diffusion_over_crack']:.3f}", f"{r['leaked_over_injected']:.4f}",
                 f"{r['crack_to_injected']:.4f}"] + \
                [f"{r['at'][t]:.4f}" for t in TIMES] + \
                [f"{r['ratio_rigid']:.4f}"] * rigid + [f"{r['wall_time']:.0f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_data(path, rows):
    path.parent.mkdir(parents=True, exist_ok=True)
    fields = ["permeability", "dx", "diffusion_over_dx", "diffusion_over_crack", "leaked",
              "carter", "ratio", "leaked_over_injected", "crack_length", "crack_to_injected",
              "wall_time"]
    if any(r["ratio_rigid"] is not None for r in rows):
        fields.append("ratio_rigid")
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(fields + [f"ratio_at_{1e3 * t:g}ms" for t in TIMES])
        for r in rows:
            writer.writerow([f"{r[name]:.6g}" for name in fields] +
                            [f"{r['at'][t]:.6g}" for t in TIMES])


def draw(path, rows, name):
    from pdflow.analysis import plots
    plt = plots.plt
    fig, (ax, resolved) = plt.subplots(1, 2, figsize=(12, 4), sharey=True)
    for r in rows:
        t, ratio = r["history"]
        keep = t > 2.0e-4
        label = f"k = {r['permeability']:.3g} m$^2$, dx = {1e3 * r['dx']:g} mm"
        ax.plot(1e3 * t[keep], ratio[keep], label=label)
        resolved.plot(np.sqrt(r["diffusivity"] * t[keep]) / r["dx"], ratio[keep], label=label)
    for axis in (ax, resolved):
        axis.axhline(1.0, color="k", lw=0.8, ls="--")
        axis.grid(alpha=0.3)
    ax.set_xlabel("t [ms]")
    ax.set_ylabel("leaked by the run / Carter's")
    ax.set_title(f"{name}: the rock's fluid over Carter's 1D leak-off")
    ax.legend(fontsize="small")
    resolved.set_xscale("log")
    resolved.set_xlabel("diffusion length sqrt(c t) / dx")
    resolved.set_title("the same against the diffusion length in cells")
    plots.save(fig, path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="pdflow-out/leak-off")
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--scene", default=SCENE)
    parser.add_argument("--runs", nargs="+", metavar="K:DX",
                        default=["3e-15:0.01", "3e-15:0.005", "3e-15:0.0025", "3e-14:0.01",
                                 "3e-14:0.005"])
    parser.add_argument("--data", default=None, help="write the table as CSV here")
    parser.add_argument("--figure", default=None, help="draw the ratio histories here")
    args = parser.parse_args()
    outdir = Path(args.output)
    outdir.mkdir(parents=True, exist_ok=True)
    cases = [tuple(float(v) for v in text.split(":")) for text in args.runs]
    rows = [measure(*run_case(outdir, args.scene, dx, k, args.ranks)) for k, dx in cases]
    print(table(rows))
    for k in sorted({k for k, _ in cases}):
        estimate = extrapolated([r for r in rows if r["permeability"] == k])
        if estimate is not None:
            print(f"k = {k:.3g}: end ratio extrapolated to dx -> 0 (first order in "
                  f"dx / sqrt(c t), two finest grids): {estimate:.4f}")
    if args.data:
        write_data(Path(args.data), rows)
    if args.figure:
        draw(Path(args.figure), rows, args.scene)
    return 0


if __name__ == "__main__":
    sys.exit(main())
