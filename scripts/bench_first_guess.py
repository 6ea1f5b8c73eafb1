#!/usr/bin/env python3
"""Would a better first guess pay? CG iterations a flow step with the step's guess
2 p^n - p^{n-1} alone, and with the Galerkin projection of the system on the span of the last
L solutions and that guess (Fischer's successive right-hand sides, as Nek5000 does for its
pressure): x0 = Q (Q^T A Q)^-1 Q^T b, Q an orthonormal basis of the span, with the step's A.

One rank, the scene at DX to T_END; the prototype forms A Q by L products a step, so only the
iteration counts mean anything, not the wall time. What a built projection would cost is
about 3 L vector passes a step (the dots, the sum, the new vector's orthogonalisation).

    python scripts/bench_first_guess.py [--scene forerunning-injection] [--dx 0.005]
        [--t-end 5e-5] [--basis 0 2 6 10 16]
"""

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def projected_guess(step, p, history):
    """p = the Galerkin solution of step's system on span(history, p) (p: the extrapolation)."""
    Q, R = np.linalg.qr(np.array(history + [p.getArray().copy()]).T)
    Q = Q[:, np.abs(np.diag(R)) > 1e-12 * abs(R[0, 0])]
    AQ = np.empty_like(Q)
    column, product = p.duplicate(), p.duplicate()
    for k in range(Q.shape[1]):
        column.setArray(Q[:, k])
        step.operator().mult(column, product)
        AQ[:, k] = product.getArray()
    p.setArray(Q @ np.linalg.solve(Q.T @ AQ, Q.T @ step._rhs.getArray()))
    step._set_prescribed(p, step._g)
    column.destroy()
    product.destroy()


def iterations(scene_name, dx, t_end, basis):
    """Mean CG iterations a step of the scene with a projection on ``basis`` solutions (0:
    the extrapolation alone)."""
    from mpi4py import MPI
    from pdflow.build import build
    from pdflow.flow import theta
    from pdflow.scene import load_scene
    history = []
    extrapolate, advance = theta.ThetaStep._extrapolate, theta.ThetaStep.step

    def guess(self, p):
        extrapolate(self, p)
        if basis and history:
            projected_guess(self, p, history)

    def step(self, p, *args, **kwargs):
        its = advance(self, p, *args, **kwargs)
        history.append(p.getArray().copy())
        del history[:-basis or len(history)]
        return its

    theta.ThetaStep._extrapolate, theta.ThetaStep.step = guess, step
    try:
        scene = load_scene(scene_name, [f"grid.dx={dx}", f"time.t_end={t_end}", "time.dt=auto",
                                        "output.times=[]", "output.damage_map_times=[]",
                                        "output.pressure_map_times=[]"])
        sim = build(scene, MPI.COMM_SELF)
        with tempfile.TemporaryDirectory() as out:
            sim.run(out)
        solver = sim.model.flow.solver
        return solver.total_iterations / solver.solves, solver.max_iterations
    finally:
        theta.ThetaStep._extrapolate, theta.ThetaStep.step = extrapolate, advance


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="forerunning-injection")
    parser.add_argument("--dx", type=float, default=0.005)
    parser.add_argument("--t-end", type=float, default=5e-5)
    parser.add_argument("--basis", type=int, nargs="+", default=[0, 2, 6, 10, 16])
    args = parser.parse_args()
    print(f"| {args.scene}, dx {args.dx:g}, to {args.t_end:g} s | CG its a step | largest |")
    print("|---|---|---|")
    for L in args.basis:
        mean, largest = iterations(args.scene, args.dx, args.t_end, L)
        label = "extrapolation alone" if L == 0 else f"projection on {L} solutions"
        print(f"| {label} | {mean:.3f} | {largest} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
