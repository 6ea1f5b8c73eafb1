#!/usr/bin/env python3
"""Case 3 (fluid injection) under the paper's fracture flow and the volume-conserving one,
side by side: crack length and damage front, tip speed, injection pressure, crack volume over
injected volume, and what carries the damage front.

Runs forerunning-injection (Eq. 2.2.3 as printed: fracture elements drop the volumetric
term) and forerunning-injection-conserved (volume_coupling conserved, transmissivity law)
with ``mpirun -n RANKS``, then writes OUTDIR/injection_models.md (a table and the front
analysis), OUTDIR/injection_models.png and OUTDIR/injection_models.json. ``--set`` goes to
both runs (e.g. ``--set grid.dx=0.005 --set time.dt=auto`` for a coarse run). A run whose
summary says it finished is read again, not repeated.

    python scripts/injection_models.py [-o pdflow-out/injection-models] [--ranks 2] [--set k=v]

The front analysis: a running crack tip cannot outrun the Rayleigh wave (c_R); a front that
moves faster is damage carried ahead, by the P wave from the injection (it reaches x at
a0 + c_p t) or by pore pressure (the fixed-skeleton diffusion front sqrt(4 D t),
D = k M / mu, M = 1 / S). Each model's damage front is set against these arrival times, and
the pore pressure at the front at the output times against the tensile strength E s_c.
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pdflow.analysis.fracture_exact import elastic_wave_speeds, rayleigh_speed  # noqa: E402
from pdflow.analysis.fronts import front_arrivals, value_at  # noqa: E402
from pdflow.scene import load_scene  # noqa: E402
from pdflow.verification.runs import finished_run, run_pdflow  # noqa: E402

MODELS = (("paper", "forerunning-injection"), ("conserved", "forerunning-injection-conserved"))
TIMES = (1e-4, 3e-4, 7e-4)
POSITIONS = (0.1, 0.2, 0.4, 0.6, 0.9)


def run_model(outdir, scene_name, overrides, ranks):
    scene = load_scene(scene_name, overrides)
    out = outdir / scene_name
    found = finished_run(out, scene)
    if found is not None:
        return found, scene
    run = run_pdflow(out, scene_name, overrides, timeout=24 * 3600, ranks=ranks)
    if run.returncode != 0:
        raise RuntimeError(f"{run.command}: {run.exit_text()}")
    return run, scene


def speeds(scene):
    m, flow = scene["material"], scene["flow"]
    c_p, _ = elastic_wave_speeds(m["E"], m["nu"], m["rho"])
    n, K_w = flow["porosity"], flow["fluid_bulk_modulus"]
    D = flow["permeability"] / flow["viscosity"] * K_w / n      # k M / mu, S = n / K_w
    return c_p, rayleigh_speed(m["E"], m["nu"], m["rho"]), D


def front_mechanism(h, scene):
    """When the damage front first passes 0.1 ... 0.9 m, against the arrival there of the P
    wave, a tip at c_R and the diffusion front (pdflow.analysis.fronts)."""
    c_p, c_R, D = speeds(scene)
    return front_arrivals(h["time"], h["damage_front"], scene["fracture"]["initial_crack"]["to"],
                          POSITIONS, c_p, c_R, D)


def pressure_at_front(run, scene):
    """Pore pressure at the damage front's column on the crack line, at each field output."""
    import h5py
    from pdflow.io.fields import read_field
    path = run.out / "fields.h5"
    with h5py.File(path, "r") as f:
        times = f["times"][()]
    dx = scene["grid"]["dx"]
    row = int(np.floor(scene["fracture"]["crack_path"]["y"] / dx))
    h = run.history()
    found = []
    for k, t in enumerate(times):
        front = value_at(h["time"], h["damage_front"], t)
        column = min(int(round(front / dx)), int(scene["domain"]["width"] / dx) - 1)
        found.append({"time": float(t), "front": front,
                      "pressure": float(read_field(path, "pressure", k)[row, column])})
    return found


def summarise(run, scene):
    h, summary = run.history(), run.summary()
    results = summary["results"]
    c_p, c_R, D = speeds(scene)
    strength = scene["material"]["E"] * results["critical_stretch"]["used"]
    return {"wall_time": summary["wall_time"],
            "crack_length": {f"{t:g}": value_at(h["time"], h["crack_length"], t) for t in TIMES},
            "damage_front": {f"{t:g}": value_at(h["time"], h["damage_front"], t) for t in TIMES},
            "max_trailing_tip_speed": results["tip_speed"]["max_trailing"],
            "mean_tip_speed": results["mean_tip_speed"],
            "rayleigh_speed": c_R, "p_wave_speed": c_p, "diffusivity": D,
            "p_inlet_max": float(h["p_inlet"].max()), "p_inlet_final": float(h["p_inlet"][-1]),
            "crack_to_injected": results["fluid_volume"]["crack_to_injected"],
            "fluid_volume": results["fluid_volume"]["final"],
            "forerunning_events": len(results["forerunning_events"]),
            "tensile_strength": strength,
            "front": front_mechanism(h, scene),
            "pressure_at_front": pressure_at_front(run, scene)}


def table(report):
    names = list(report)
    lines = ["| quantity | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]

    def add(label, values):
        lines.append(f"| {label} | " + " | ".join(values) + " |")
    for t in TIMES:
        add(f"crack length at {t * 1e3:g} ms [m]",
            [f"{report[n]['crack_length'][f'{t:g}']:.3f}" for n in names])
        add(f"damage front at {t * 1e3:g} ms [m]",
            [f"{report[n]['damage_front'][f'{t:g}']:.3f}" for n in names])
    add("max tip speed (trailing) [m/s]", [f"{report[n]['max_trailing_tip_speed']:.4g}"
                                          for n in names])
    add("mean tip speed [m/s]", [f"{report[n]['mean_tip_speed']:.4g}" for n in names])
    add("Rayleigh speed c_R [m/s]", [f"{report[n]['rayleigh_speed']:.4g}" for n in names])
    add("max injection pressure [Pa]", [f"{report[n]['p_inlet_max']:.4g}" for n in names])
    add("crack volume / injected at t_end", [f"{report[n]['crack_to_injected']:.3g}"
                                             for n in names])
    add("forerunning events", [str(report[n]["forerunning_events"]) for n in names])
    add("wall time [s]", [f"{report[n]['wall_time']:.0f}" for n in names])
    return "\n".join(lines)


def front_table(report):
    lines = ["| model | x [m] | damage front there at [s] | P wave from the crack [s] | "
             "running tip at c_R [s] | diffusion front [s] | carried by |",
             "|---|---|---|---|---|---|---|"]
    for name, r in report.items():
        for f in r["front"]:
            lines.append(f"| {name} | {f['x']:g} | {f['time']:.3g} | {f['p_wave']:.3g} | "
                         f"{f['rayleigh_tip']:.3g} | {f['diffusion']:.3g} | "
                         f"{f['carried_by']} |")
    return "\n".join(lines)


def plot(path, runs):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for name, (run, scene) in runs.items():
        h = run.history()
        t = h["time"] * 1e3
        axes[0, 0].plot(t, h["crack_length"], label=f"{name}: main crack")
        axes[0, 0].plot(t, h["damage_front"], ls="--", label=f"{name}: damage front")
        axes[0, 1].plot(t, h["tip_speed"], label=name)
        axes[1, 0].plot(t, h["p_inlet"] / 1e6, label=name)
        ratio = np.divide(h["volume_crack"], h["volume_injected"],
                          out=np.full_like(h["volume_crack"], np.nan),
                          where=h["volume_injected"] > 0)
        axes[1, 1].plot(t, ratio, label=name)
    c_R = speeds(scene)[1]
    axes[0, 1].axhline(c_R, color="k", lw=0.8, ls=":", label="Rayleigh speed")
    for ax, label in zip(axes.ravel(), ("crack length [m]", "tip speed (trailing) [m/s]",
                                        "injection pressure [MPa]",
                                        "crack volume / injected volume")):
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize="x-small")
    for ax in axes[1]:
        ax.set_xlabel("time [ms]")
    fig.suptitle("case 3: the paper's fracture flow against the volume-conserving one")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="pdflow-out/injection-models")
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args()
    outdir = Path(args.output)
    outdir.mkdir(parents=True, exist_ok=True)
    runs = {name: run_model(outdir, scene, args.set, args.ranks) for name, scene in MODELS}
    report = {name: summarise(run, scene) for name, (run, scene) in runs.items()}
    text = table(report) + "\n\n" + front_table(report) + "\n"
    (outdir / "injection_models.md").write_text(text)
    (outdir / "injection_models.json").write_text(json.dumps(report, indent=2))
    plot(outdir / "injection_models.png", runs)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
