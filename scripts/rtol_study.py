#!/usr/bin/env python3
"""The flow solver's tolerance chosen by its errors and its run time.

For each relative tolerance of the flow KSP (``flow.solver.ksp_rtol``): the consolidation
column's errors against the exact solution (relative L2 of u_top and p_bottom) and the
saturated forerunning cases (case 2 under crack-face pressure, case 3 under injection;
case 1 is dry and has no flow solve) at one grid: crack length at 0.3, 0.6 and 1 ms,
forerunning events, mean CG iterations a step and the flow's share of the wall time. The
loosest tolerance is the one whose consolidation errors keep three digits of the tightest's
and whose crack histories stay within one dx of it (at 0.3, 0.6 and 1 ms, and over the
whole history), with the same events. Writes
OUTDIR/rtol.csv and OUTDIR/rtol.md; finished runs are read again.

    python scripts/rtol_study.py [-o pdflow-out/rtol-study] [--ranks 2] [--dx 0.005]
        [--rtols 1e-10 1e-9 1e-8 1e-7 1e-6]
"""

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pdflow.analysis.fronts import value_at  # noqa: E402
from pdflow.scene import load_scene  # noqa: E402
from pdflow.verification.runs import finished_run, run_pdflow  # noqa: E402

RTOLS = (1e-10, 1e-9, 1e-8, 1e-7, 1e-6)
TIMES = (3e-4, 6e-4, 1e-3)
CASES = ("forerunning-saturated", "forerunning-injection")
COLUMNS = ("scene", "rtol", "u_top_l2", "p_bottom_l2", "crack_0.3ms", "crack_0.6ms",
           "crack_1ms", "crack_gap_dx", "events", "iterations_mean", "flow_seconds",
           "wall_time")


def overrides(scene, rtol, dx):
    found = [f"flow.solver.ksp_rtol={rtol:g}"]
    if scene != "consolidation":
        found += [f"grid.dx={dx}", "time.dt=auto", "output.times=[]",
                  "output.damage_map_times=[]", "output.pressure_map_times=[]"]
    return found


def run(out, scene, rtol, dx, ranks):
    """The finished run of one scene at one tolerance (read again if it is there)."""
    settings = overrides(scene, rtol, dx)
    path = out / f"{scene}-rtol{rtol:g}"
    found = finished_run(path, load_scene(scene, settings))
    if found is not None:
        return found
    done = run_pdflow(path, scene, settings, timeout=24 * 3600, ranks=ranks)
    if done.returncode != 0:
        raise SystemExit(f"{done.command}: {done.exit_text()}")
    return done


def measure(scene, rtol, result):
    summary, history = result.summary(), result.history()
    stages = summary["time_per_stage"]
    row = {"scene": scene, "rtol": rtol, "wall_time": summary["wall_time"],
           "iterations_mean": summary["flow_solver"]["iterations_mean"],
           "flow_seconds": stages.get("Flow solve", 0.0) + stages.get("Flow assembly", 0.0)}
    results = summary["results"]
    if scene == "consolidation":
        row["u_top_l2"] = results["error"]["u_top"]["rel_l2"]
        row["p_bottom_l2"] = results["error"]["p_bottom"]["rel_l2"]
    else:
        for t in TIMES:
            row[f"crack_{t * 1e3:g}ms"] = value_at(history["time"], history["crack_length"], t)
        row["events"] = len(results["forerunning_events"])
        row["history"] = (np.asarray(history["time"]), np.asarray(history["crack_length"]))
    return row


def crack_gaps(rows, dx):
    """Each crack history's largest distance from the tightest tolerance's, over the whole
    run, in dx (at the tightest run's history times): a crack that reaches the specimen's
    end early says little at three fixed times."""
    tightest = min(row["rtol"] for row in rows)
    reference = {row["scene"]: row["history"] for row in rows
                 if row["rtol"] == tightest and "history" in row}
    for row in rows:
        if "history" in row:
            t_ref, c_ref = reference[row["scene"]]
            t, c = row["history"]
            row["crack_gap_dx"] = float(np.abs(np.interp(t_ref, t, c) - c_ref).max() / dx)


def verdicts(rows, dx):
    """Per tolerance: whether it keeps the tightest tolerance's answers."""
    tightest = min(row["rtol"] for row in rows)
    reference = {row["scene"]: row for row in rows if row["rtol"] == tightest}
    found = {}
    for rtol in sorted({row["rtol"] for row in rows}):
        same = []
        for row in (r for r in rows if r["rtol"] == rtol):
            ref = reference[row["scene"]]
            if row["scene"] == "consolidation":
                same += [abs(row[k] / ref[k] - 1.0) < 5e-4 for k in ("u_top_l2", "p_bottom_l2")]
            else:
                same += [abs(row[f"crack_{t * 1e3:g}ms"] - ref[f"crack_{t * 1e3:g}ms"])
                         <= dx * (1 + 1e-9) for t in TIMES]
                same.append(row["events"] == ref["events"])
                same.append(row["crack_gap_dx"] <= 1.0 + 1e-9)
        found[rtol] = all(same)
    return found


def cell(value, fmt):
    return "-" if value is None else format(value, fmt)


def markdown(rows, keeps):
    lines = ["| scene | rtol | u_top L2 | p_bottom L2 | crack 0.3 / 0.6 / 1 ms [m] | "
             "largest crack gap [dx] | events | CG its a step | flow [s] | wall [s] |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        cracks = " / ".join(cell(row.get(f"crack_{t * 1e3:g}ms"), ".4f") for t in TIMES) \
            if row["scene"] != "consolidation" else "-"
        lines.append(f"| {row['scene']} | {row['rtol']:g} | {cell(row.get('u_top_l2'), '.5e')} | "
                     f"{cell(row.get('p_bottom_l2'), '.5e')} | {cracks} | "
                     f"{cell(row.get('crack_gap_dx'), '.2f')} | "
                     f"{cell(row.get('events'), 'd')} | {row['iterations_mean']:.2f} | "
                     f"{row['flow_seconds']:.1f} | {row['wall_time']:.1f} |")
    lines.append("")
    lines.append("keeps the tightest tolerance's answers: " + ", ".join(
        f"{rtol:g} {'yes' if ok else 'no'}" for rtol, ok in keeps.items()))
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="pdflow-out/rtol-study")
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--dx", type=float, default=0.005)
    parser.add_argument("--rtols", type=float, nargs="+", default=list(RTOLS))
    args = parser.parse_args()
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for rtol in args.rtols:
        for scene in ("consolidation",) + CASES:
            rows.append(measure(scene, rtol, run(out, scene, rtol, args.dx, args.ranks)))
            print({k: v for k, v in rows[-1].items() if k != "history"}, flush=True)
    crack_gaps(rows, args.dx)
    keeps = verdicts(rows, args.dx)
    with open(out / "rtol.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    text = markdown(rows, keeps)
    (out / "rtol.md").write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
