#!/usr/bin/env python3
"""Strong scaling of the PD-only and the coupled step on a 1e6-point grid.

Runs ``scripts/scenes/scaling-pd.yaml`` and ``scaling-coupled.yaml`` with
``mpirun -n N python -m pdflow run`` (the coupled one with the default flow preconditioner and
with ``-flow_pc_type mg``) for each N of ``--ranks`` (default 1, 2; an
oversubscribed 4 is run with ``--check 4`` for correctness only: its timing means nothing on
2 cores), and records one CSV per point (scene, ranks, commit, host, wall time per step,
time per stage from the run's named stages, peak memory per point). Prints one table with
the strong-scaling efficiency T(1) / (N T(N)) and the coupled/PD cost ratio.

    python scripts/bench_scaling.py [-o pdflow-out/scaling] [--ranks 1 2] [--check 4]
    python scripts/bench_scaling.py --record SUMMARY.json --csv POINT.csv   (job scripts)

The time per step excludes set-up (grid, matrices, stable-step analysis): it is the stepper's
wall time divided by its steps, and the stages split that time.
"""

import argparse
import csv
import json
import os
import socket
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
# benchmark case -> (scene, PETSc options): the coupled step with the default flow
# preconditioner (block Jacobi / ICC(1)) and with pdflow's geometric multigrid, whose CG
# iteration count does not depend on the ranks.
SCENES = {"pd": (os.path.join(HERE, "scenes", "scaling-pd.yaml"), []),
          "coupled": (os.path.join(HERE, "scenes", "scaling-coupled.yaml"), []),
          "coupled-mg": (os.path.join(HERE, "scenes", "scaling-coupled.yaml"),
                         ["-flow_pc_type", "mg"])}
STAGES = ("PD force", "Flow solve", "Flow assembly", "Update", "History", "Output")


def commit():
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE,
                              capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def record(summary_path, csv_path, label=None):
    """One CSV row (with a header) from a run's summary.json."""
    with open(summary_path) as f:
        summary = json.load(f)
    steps = max(summary["steps"], 1)
    row = {"scene": label or summary["scene"], "ranks": summary["mpi_size"],
           "points": summary["grid"]["points"], "steps": summary["steps"],
           "commit": commit(), "host": socket.gethostname(),
           "wall_per_step_s": summary["wall_time"] / steps,
           "bytes_per_point": summary["memory"]["bytes_per_point"],
           "cg_iterations_per_step": (summary.get("flow_solver") or {}).get("iterations_mean", 0.0)}
    for stage in STAGES:
        row[f"{stage} per step [s]"] = summary["time_per_stage"].get(stage, 0.0) / steps
    with open(csv_path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(row))
        writer.writeheader()
        writer.writerow(row)
    return row


def run_point(scene_key, ranks, outdir, oversubscribe):
    case = os.path.join(outdir, f"{scene_key}-n{ranks}")
    scene, options = SCENES[scene_key]
    command = ["mpirun", "-n", str(ranks)] + (["--oversubscribe"] if oversubscribe else []) + \
        [sys.executable, "-m", "pdflow", "run", scene, "-o", case] + options
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    subprocess.run(command, check=True, env=env, stdout=subprocess.DEVNULL)
    return record(os.path.join(case, "summary.json"),
                  os.path.join(outdir, f"{scene_key}-n{ranks}.csv"), scene_key), case


def largest_difference(case_a, case_b):
    """The largest difference of any history column, relative to that column's largest
    value (pdflow.analysis.histories), leaving out the KSP iteration counts, which depend
    on the blocks of block Jacobi (one a rank)."""
    from pdflow.analysis.histories import compare_histories
    from pdflow.io import read_history
    found = compare_histories(read_history(case_a), read_history(case_b), rtol=0.0)
    return max(c.relative for c in found.columns if c.name not in ("time", "flow_iterations"))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default=os.path.join("pdflow-out", "scaling"))
    parser.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--check", type=int, nargs="*", default=[4],
                        help="oversubscribed rank counts run for correctness only")
    parser.add_argument("--record", metavar="SUMMARY", help="only turn a summary into a CSV")
    parser.add_argument("--csv", metavar="PATH", help="with --record: the CSV to write")
    parser.add_argument("--label", help="with --record: the case name (default: the scene's)")
    args = parser.parse_args()
    if args.record:
        record(args.record, args.csv or "point.csv", args.label)
        return
    os.makedirs(args.output, exist_ok=True)
    rows, cases = {}, {}
    for key in SCENES:
        for ranks in args.ranks:
            rows[key, ranks], cases[key, ranks] = run_point(key, ranks, args.output, False)
        for ranks in args.check:
            _, case = run_point(key, ranks, args.output, oversubscribe=True)
            difference = largest_difference(cases[key, args.ranks[0]], case)
            print(f"{key}: oversubscribed -n {ranks} (correctness only): probes differ from "
                  f"-n {args.ranks[0]} by {difference:.2e} relative")
    print_table(rows, args.ranks)


def print_table(rows, rank_counts):
    base = min(rank_counts)
    print("| case | ranks | s/step | efficiency | " + " | ".join(STAGES) +
          " | CG its/step | B/point |")
    print("|---" * (6 + len(STAGES)) + "|")
    for (key, ranks), row in sorted(rows.items()):
        t1 = rows[key, base]["wall_per_step_s"] * base
        efficiency = t1 / (ranks * row["wall_per_step_s"])
        stages = " | ".join(f"{row[f'{s} per step [s]']:.4f}" for s in STAGES)
        print(f"| {key} | {ranks} | {row['wall_per_step_s']:.4f} | {efficiency:.2f} | {stages} "
              f"| {row['cg_iterations_per_step']:.1f} | {row['bytes_per_point']:.0f} |")
    coupled = [key for key in SCENES if key != "pd"]
    best_base = min(rows[key, base]["wall_per_step_s"] for key in coupled)
    for ranks in rank_counts:
        times = {key: rows[key, ranks]["wall_per_step_s"] for key in coupled}
        best = min(times, key=times.get)
        ratio = times[best] / rows["pd", ranks]["wall_per_step_s"]
        # the honest efficiency: fastest coupled solver at N ranks against the fastest at 1
        efficiency = best_base * base / (ranks * times[best])
        print(f"-n {ranks}: fastest coupled case {best}, coupled / PD-only cost per step "
              f"{ratio:.2f}, efficiency against the fastest -n {base} case {efficiency:.2f}")


if __name__ == "__main__":
    main()
