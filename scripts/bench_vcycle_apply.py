#!/usr/bin/env python3
"""The fused V-cycle's apply, double against single precision (-flow_mg_fused_single), on the
flow system of a run: the scene at DX to T_END (2e-5 s: a crack that has begun to grow in
case 3), then both cycles built on its multigrid and stencil and applied to the same vector,
taking turns, 40 applies a turn, 9 turns; medians, ms an apply, and their ratio (paired
within one process, so the ratio holds on a noisy machine better than either time).

    mpirun -n 2 python scripts/bench_vcycle_apply.py [--scene forerunning-injection]
        [--dx 0.0025] [--t-end 2e-5]
"""

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="forerunning-injection")
    parser.add_argument("--dx", type=float, default=0.0025)
    parser.add_argument("--t-end", type=float, default=2e-5)
    args = parser.parse_args()
    from mpi4py import MPI
    from pdflow.build import build
    from pdflow.flow import vcycle
    from pdflow.scene import load_scene
    scene = load_scene(args.scene, [f"grid.dx={args.dx}", f"time.t_end={args.t_end}",
                                    "time.dt=auto", "output.times=[]",
                                    "output.damage_map_times=[]", "output.pressure_map_times=[]"])
    sim = build(scene, MPI.COMM_WORLD)
    with tempfile.TemporaryDirectory() as out:
        sim.run(out)
    step = sim.model.flow.solver
    if step.multigrid is None or step.stencil is None:
        raise SystemExit(f"{args.scene}: its flow solver has no fused multigrid cycle")
    cycles = {precision: vcycle.FusedVCycle(step.multigrid, step.stencil,
                                            in_single=precision == "single")
              for precision in ("double", "single")}
    for cycle in cycles.values():
        cycle.setUp(None)
    b = step._rhs.duplicate()
    b.setRandom()
    y = b.duplicate()
    times = {precision: [] for precision in cycles}
    for _ in range(9):
        for precision, cycle in cycles.items():
            MPI.COMM_WORLD.Barrier()
            start = time.perf_counter()
            for _ in range(40):
                cycle.apply(None, b, y)
            times[precision].append((time.perf_counter() - start) / 40 * 1e3)
    double, single = (float(np.median(times[p])) for p in ("double", "single"))
    if MPI.COMM_WORLD.rank == 0:
        print(f"{args.scene}, dx {args.dx:g}, {MPI.COMM_WORLD.size} rank(s), "
              f"{cycles['double'].levels()} of {len(step.multigrid.levels)} levels fused: "
              f"double {double:.3f}, single {single:.3f} ms an apply, single / double "
              f"{single / double:.3f}")
    for cycle in cycles.values():
        cycle.release()
    return 0


if __name__ == "__main__":
    sys.exit(main())
