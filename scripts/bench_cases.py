#!/usr/bin/env python3
"""The paper's three forerunning cases timed stage by stage, optionally beside another
checkout of pdflow in the same run.

Each case runs as a user runs it (``python -m pdflow run``, under ``mpirun`` for more than
one rank) with no field output; the stage times come from its summary.json (the slowest
rank's), per step, with the flow's share against the PD force: ``Flow solve`` + ``Flow
assembly`` over ``PD force``. With ``--against TREE`` every case also runs from that source
tree (a git worktree of an earlier commit, say), and with ``--against-options "OPTS"`` with
these PETSc options added (from this tree unless --against is given too: the fused V-cycle
against PCMG is ``--against-options "-flow_mg_fused false"``); the two take turns, and the
table gives both and their ratio. The crack length at the end is printed beside, so that a speed-up
shows the same answer.

    python scripts/bench_cases.py [--dx 0.005] [--t-end 1e-4] [--ranks 2]
        [--cases dry saturated injection] [--against /path/to/other/checkout]
        [--against-options "PETSc options of the other run"]
        [--repeats 1] [-o pdflow-out/bench-cases] [PETSc options after --]
"""

import argparse
import json
import statistics
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENES = {"dry": "forerunning-dry", "saturated": "forerunning-saturated",
          "injection": "forerunning-injection"}
STAGES = ("PD force", "Flow solve", "Flow assembly", "Update", "History")


def run(tree, out, scene, args, extra):
    settings = [f"grid.dx={args.dx}", f"time.t_end={args.t_end}", "time.dt=auto",
                "output.times=[]", "output.damage_map_times=[]", "output.pressure_map_times=[]"]
    command = [sys.executable, "-m", "pdflow", "run", scene, "-o", str(out)]
    for setting in settings:
        command += ["--set", setting]
    command += extra
    if args.ranks > 1:
        command = ["mpirun", "--oversubscribe", "-n", str(args.ranks)] + command
    env = dict(os.environ, PYTHONPATH=str(tree), OMPI_ALLOW_RUN_AS_ROOT="1",
               OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    start = time.perf_counter()
    done = subprocess.run(command, cwd=tree, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed ({done.returncode}):\n{done.stderr[-2000:]}")
    summary = json.loads((out / "summary.json").read_text())
    summary["process_seconds"] = time.perf_counter() - start
    return summary


def per_step(summary):
    stages = summary["time_per_stage"]
    steps = max(summary["steps"], 1)
    found = {stage: 1e3 * stages.get(stage, 0.0) / steps for stage in STAGES}
    found["flow / PD"] = (found["Flow solve"] + found["Flow assembly"]) / found["PD force"]
    found["wall"] = summary["wall_time"]
    found["crack"] = summary["results"].get("crack_length_final")
    found["iterations"] = (summary.get("flow_solver") or {}).get("iterations_mean")
    return found


def median(timings):
    """Each time's median over repeated runs; the crack and the iterations are the first
    run's (the runs are the same computation)."""
    first = timings[0]
    return {key: first[key] if key in ("crack", "iterations")
            else statistics.median(t[key] for t in timings) for key in first}


def row(label, timing):
    its = "-" if timing["iterations"] is None else f"{timing['iterations']:.2f}"
    return (f"| {label} | " + " | ".join(f"{timing[s]:.2f}" for s in STAGES) +
            f" | {timing['flow / PD']:.2f} | {its} | {timing['wall']:.1f} | "
            f"{timing['crack']} |")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dx", type=float, default=0.005)
    parser.add_argument("--t-end", type=float, default=1e-4)
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--cases", nargs="+", default=list(SCENES), choices=list(SCENES))
    parser.add_argument("--against", type=Path, default=None,
                        help="another pdflow source tree, timed beside this one")
    parser.add_argument("--against-options", default="",
                        help="PETSc options added to the other run")
    parser.add_argument("--repeats", type=int, default=1,
                        help="runs a case and tree (taking turns); the table gives medians")
    parser.add_argument("-o", "--output", type=Path, default=Path("pdflow-out/bench-cases"))
    args, extra = parser.parse_known_args()
    extra = [e for e in extra if e != "--"]
    runs = [("this", ROOT, extra)]
    if args.against or args.against_options:
        runs.append(("against", (args.against or ROOT).resolve(),
                     extra + args.against_options.split()))
    print(f"dx = {args.dx} m, t_end = {args.t_end} s, {args.ranks} rank(s); ms a step")
    for label, tree, options in runs:
        print(f"{label}: {tree} {' '.join(options)}")
    print("| case, tree | " + " | ".join(STAGES) + " | flow / PD | CG its | wall [s] | crack [m] |")
    print("|---" * (len(STAGES) + 5) + "|")
    for case in args.cases:
        repeated = {label: [] for label, _, _ in runs}
        for repeat in range(args.repeats):
            for label, tree, options in runs:
                out = args.output / f"{case}-{label}-{repeat}"
                repeated[label].append(per_step(run(tree, out.resolve(), SCENES[case], args,
                                                    options)))
        timings = {label: median(found) for label, found in repeated.items()}
        for label in timings:
            print(row(f"{case}, {label}", timings[label]), flush=True)
        if len(timings) == 2:
            print(f"| {case}: wall against / this | {timings['against']['wall'] / timings['this']['wall']:.2f} |")


if __name__ == "__main__":
    main()
