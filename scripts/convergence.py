#!/usr/bin/env python3
"""delta- and m_r-convergence of the consolidation column, with error against run time.

Runs the paper's two studies (section 4) under ``mpirun -n 2``:
  m_r study:   delta = 15 mm, m_r = 2, 3, 4, 5
  delta study: m_r = 2, delta = 12, 15, 18, 20 mm
each with ``time.dt = auto`` (0.9 of the stable bound of the saturated lattice, which
shrinks with dx), and writes, in OUTDIR: convergence.csv, convergence.md (the table) and
error_vs_runtime.png (error against wall time, log-log, one labelled marker per run).

The column is 3 m tall (for delta = 18 mm, dx = 9 mm: 333 cells, 2.997 m; the exact solution
uses the height run) and a few cells wide: its sides are symmetry planes, which make the
answer exactly one-dimensional whatever the width (tests/test_consolidation.py shows it).

    python scripts/convergence.py [--scene consolidation] [-o pdflow-out/convergence] [--ranks 2]
"""

import argparse
import csv
import json
import math
import os
import subprocess
import sys

STUDIES = [("m_r", 0.015, m_r) for m_r in (2, 3, 4, 5)] + \
          [("delta", delta, 2) for delta in (0.012, 0.015, 0.018, 0.020)]
COLUMN_HEIGHT = 3.0


def run_case(scene, outdir, horizon, m_r, ranks):
    dx = horizon / m_r
    cells_high = round(COLUMN_HEIGHT / dx)
    cells_wide = 2 * math.floor(m_r)
    height, width = cells_high * dx, cells_wide * dx
    overrides = {"grid.dx": dx, "grid.m_r": m_r, "domain.height": height,
                 "domain.width": width, "time.dt": "auto", "output.times": "[]",
                 "probes.0.at": f"[{width / 2}, {height}]", "probes.1.at": f"[{width / 2}, 0.0]"}
    command = ["mpirun", "--oversubscribe", "-n", str(ranks), sys.executable, "-m", "pdflow",
               "run", scene, "-o", outdir]
    for key, value in overrides.items():
        command += ["--set", f"{key}={value}"]
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    subprocess.run(command, check=True, env=env, stdout=subprocess.DEVNULL)
    with open(os.path.join(outdir, "summary.json")) as f:
        summary = json.load(f)
    error = summary["results"]["error"]
    return {"delta_mm": round(horizon * 1e3, 3), "m_r": m_r, "dx_mm": round(dx * 1e3, 4),
            "points": summary["grid"]["points"], "height_m": round(height, 6),
            "dt_s": summary["dt"], "steps": summary["steps"],
            "wall_s": round(summary["wall_time"], 2),
            "u_top_rel_l2": error["u_top"]["rel_l2"], "p_bottom_rel_l2": error["p_bottom"]["rel_l2"],
            "u_top_rel_max": error["u_top"]["rel_max"],
            "p_bottom_rel_max": error["p_bottom"]["rel_max"]}


def write_table(rows, outdir):
    keys = list(rows[0])
    with open(os.path.join(outdir, "convergence.csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)
    lines = ["| study | delta [mm] | m_r | dx [mm] | points | dt [s] | steps | wall [s] | "
             "u_top rel L2 | p_bottom rel L2 |", "|---" * 10 + "|"]
    for row in rows:
        lines.append(f"| {row['study']} | {row['delta_mm']:g} | {row['m_r']} | "
                     f"{row['dx_mm']:g} | {row['points']} | {row['dt_s']:.3g} | {row['steps']} | "
                     f"{row['wall_s']:.1f} | {row['u_top_rel_l2']:.2e} | "
                     f"{row['p_bottom_rel_l2']:.2e} |")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(outdir, "convergence.md"), "w") as f:
        f.write(text)
    return text


def plot(rows, outdir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, key, title in ((axes[0], "u_top_rel_l2", "u_top"),
                           (axes[1], "p_bottom_rel_l2", "p_bottom")):
        for study, marker in (("m_r", "o"), ("delta", "s")):
            chosen = [r for r in rows if r["study"] == study]
            ax.loglog([r["wall_s"] for r in chosen], [r[key] for r in chosen], marker,
                      label=f"{study} study", ms=7, mfc="none" if study == "delta" else None)
            for r in chosen:
                ax.annotate(f"d={r['delta_mm']:g}, m_r={r['m_r']}", (r["wall_s"], r[key]),
                            textcoords="offset points", xytext=(5, 4), fontsize=7)
        ax.set_xlabel("wall time, mpirun -n 2 [s]")
        ax.set_ylabel(f"relative L2 error of {title}")
        ax.set_title(f"{title} against the exact u-p column")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(os.path.join(outdir, "error_vs_runtime.png"), dpi=130)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="consolidation")
    parser.add_argument("-o", "--output", default=os.path.join("pdflow-out", "convergence"))
    parser.add_argument("--ranks", type=int, default=2)
    args = parser.parse_args()
    os.makedirs(args.output, exist_ok=True)
    rows = []
    for study, horizon, m_r in STUDIES:
        case = os.path.join(args.output, f"{study}-d{horizon * 1e3:g}mm-m{m_r}")
        row = {"study": study, **run_case(args.scene, case, horizon, m_r, args.ranks)}
        rows.append(row)
        print(f"{study:>5s} delta = {row['delta_mm']:5g} mm  m_r = {m_r}  wall {row['wall_s']:7.1f} s"
              f"  u_top {row['u_top_rel_l2']:.2e}  p_bottom {row['p_bottom_rel_l2']:.2e}",
              flush=True)
    print(write_table(rows, args.output))
    plot(rows, args.output)


if __name__ == "__main__":
    main()
