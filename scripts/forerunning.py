#!/usr/bin/env python3
"""The paper's three forerunning cases under MPI, and their crack lengths in one figure.

Runs forerunning-dry, forerunning-saturated and forerunning-injection with
``mpirun -n RANKS python -m pdflow run`` (each writes its own folder with damage and
pressure maps), then draws crack length against time for the three with the forerunning
instants marked (the paper's Fig. 6.6) and prints one line per case: wall time, crack
length at t_end, the forerunning events. ``--set`` overrides go to every case, e.g.
``--set grid.dx=0.005 --set time.dt=auto`` for a quick coarse run.

    python scripts/forerunning.py [-o pdflow-out/forerunning] [--ranks 2] [--set k=v ...]
"""

import argparse
import csv
import json
import os
import subprocess
import sys

CASES = [("forerunning-dry", "case 1: dry, crack-face pressure"),
         ("forerunning-saturated", "case 2: saturated, crack-face pressure"),
         ("forerunning-injection", "case 3: saturated, injection")]


def run_case(scene, outdir, ranks, overrides):
    command = ["mpirun", "--oversubscribe", "-n", str(ranks), sys.executable, "-m", "pdflow",
               "run", scene, "-o", outdir]
    for text in overrides:
        command += ["--set", text]
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    subprocess.run(command, check=True, env=env, stdout=subprocess.DEVNULL)
    with open(os.path.join(outdir, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(outdir, "history.csv")) as f:
        rows = list(csv.DictReader(f))
    times = [float(r["time"]) for r in rows]
    lengths = [float(r["crack_length"]) for r in rows]
    return summary, times, lengths


def describe(label, summary):
    results = summary["results"]
    events = results["forerunning_events"]
    text = (f"{label}: wall {summary['wall_time']:.1f} s, crack length at "
            f"{summary['time_reached']:.3g} s = {results['crack_length_final']:.4g} m, "
            f"{len(events)} forerunning event(s)")
    return text + "".join(f"\n    at {e['time']:.4g} s, {e['distance_ahead']:.4g} m ahead of "
                          f"the tip at {e['tip']:.4g} m" for e in events)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default=os.path.join("pdflow-out", "forerunning"))
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args()
    os.makedirs(args.output, exist_ok=True)
    from pdflow.analysis.fracture_plots import plot_crack_lengths
    cases, report = [], {}
    for scene, label in CASES:
        summary, times, lengths = run_case(scene, os.path.join(args.output, scene), args.ranks,
                                           args.set)
        print(describe(label, summary), flush=True)
        report[scene] = {"wall_time": summary["wall_time"],
                         "time_per_stage": summary["time_per_stage"],
                         **{k: summary["results"][k] for k in
                            ("crack_length_final", "forerunning_events", "mean_tip_speed",
                             "max_tip_speed")}}
        marks = summary["parameters"]["output"]["damage_map_times"] or \
            summary["parameters"]["output"]["times"]
        cases.append({"label": label, "times": times, "lengths": lengths,
                      "events": summary["results"]["forerunning_events"], "marks": marks})
    plot_crack_lengths(os.path.join(args.output, "crack_lengths.png"), cases)
    with open(os.path.join(args.output, "forerunning.json"), "w") as f:
        json.dump(report, f, indent=2)


if __name__ == "__main__":
    main()
