#!/usr/bin/env python3
"""The paper's three forerunning cases under MPI, and their crack lengths in one figure.

Runs forerunning-dry, forerunning-saturated, forerunning-injection and
forerunning-injection-conserved with
``mpirun -n RANKS python -m pdflow run`` (each writes its own folder with damage and
pressure maps), then draws crack length against time for the three with the forerunning
instants marked (the paper's Fig. 6.6) and prints one line per case: wall time, crack
length at t_end, the forerunning events, and when the damage front passed points of the
crack line against the P wave, a tip at the Rayleigh speed and pore-pressure diffusion
(pdflow.analysis.fronts). A case that finished in OUTDIR is read again, not repeated.
``--set`` overrides go to every case, e.g.
``--set grid.dx=0.005 --set time.dt=auto`` for a quick coarse run.

    python scripts/forerunning.py [-o pdflow-out/forerunning] [--ranks 2] [--set k=v ...]
"""

import argparse
import json
import os

CASES = [("forerunning-dry", "case 1: dry, crack-face pressure"),
         ("forerunning-saturated", "case 2: saturated, crack-face pressure"),
         ("forerunning-injection", "case 3: saturated, injection"),
         ("forerunning-injection-conserved", "case 3, volume-conserving fracture flow")]


def run_case(scene, outdir, ranks, overrides):
    """(summary, times, crack lengths, damage fronts) of one case; a finished run of the same
    scene in ``outdir`` is read again, not repeated, and a killed one continued."""
    from pdflow.io import read_run
    from pdflow.verification.runs import study_run
    run = study_run(outdir, scene, overrides, ranks)
    if run.returncode != 0:
        raise RuntimeError(f"{run.command}: {run.exit_text()}")
    done = read_run(outdir)
    h = done.history
    return done.summary, h["time"], h["crack_length"], h["damage_front"]


def fronts_of(summary, times, fronts):
    """The damage front's arrivals against the P wave, a tip at c_R and, saturated, the
    fixed-skeleton diffusion front (pdflow.analysis.fronts)."""
    from pdflow.analysis.fracture_exact import elastic_wave_speeds, rayleigh_speed
    from pdflow.analysis.fronts import front_arrivals
    scene = summary["parameters"]
    m, flow = scene["material"], scene["flow"]
    c_p, _ = elastic_wave_speeds(m["E"], m["nu"], m["rho"])
    D = None
    if flow is not None:
        D = flow["permeability"] / flow["viscosity"] * flow["fluid_bulk_modulus"] / \
            flow["porosity"]
    return front_arrivals(times, fronts, scene["fracture"]["initial_crack"]["to"],
                          (0.1, 0.2, 0.4, 0.6, 0.9), c_p, rayleigh_speed(m["E"], m["nu"], m["rho"]),
                          D)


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
        summary, times, lengths, fronts = run_case(scene, os.path.join(args.output, scene),
                                                   args.ranks, args.set)
        print(describe(label, summary), flush=True)
        arrivals = fronts_of(summary, times, fronts)
        for a in arrivals:
            print(f"    damage front at x = {a['x']:g} m at {a['time']:.3g} s (P wave "
                  f"{a['p_wave']:.3g} s, tip at c_R {a['rayleigh_tip']:.3g} s"
                  + (f", diffusion {a['diffusion']:.3g} s" if a["diffusion"] is not None else "")
                  + f"): {a['carried_by']}")
        report[scene] = {"wall_time": summary["wall_time"],
                         "time_per_stage": summary["time_per_stage"],
                         **{k: summary["results"][k] for k in
                            ("crack_length_final", "forerunning_events", "mean_tip_speed",
                             "max_tip_speed", "tip_speed")},
                         "front_arrivals": arrivals}
        marks = summary["parameters"]["output"]["damage_map_times"] or \
            summary["parameters"]["output"]["times"]
        cases.append({"label": label, "times": list(times), "lengths": list(lengths),
                      "fronts": list(fronts),
                      "events": summary["results"]["forerunning_events"], "marks": marks})
    plot_crack_lengths(os.path.join(args.output, "crack_lengths.png"), cases)
    with open(os.path.join(args.output, "forerunning.json"), "w") as f:
        json.dump(report, f, indent=2)


if __name__ == "__main__":
    main()
