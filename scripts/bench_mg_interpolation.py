#!/usr/bin/env python3
"""Would a multigrid that sees the crack pay? The flow system of a fractured run, solved by
PCG with V(1,1) cycles of each interpolation and smoother, counted in iterations.

The system is taken from a real run: ``forerunning-injection`` at DX to T_END on one rank
(its last step's A, right-hand side and p^{n+1}), and from the same scene at 2e-6 s, before
the crack has grown (the unfractured count). Serial scipy, not pdflow's solver: what is
compared is the number of cycles, the quantity an operator-dependent hierarchy could cut.

- interpolation: ``bilinear`` (pdflow's geometric multigrid: every other node, the last one
  kept, Galerkin coarse operators) or ``boxmg`` (Dendy's black-box weights from each level's
  9-point stencil: an edge node from its two coarse neighbours by the stencil collapsed
  across the line, a cell centre from the four corners through its edge neighbours);
- smoother: damped Jacobi (0.8: pdflow's), l1-Jacobi (1 / sum_j |a_ij|, convergent for any
  SPD matrix), symmetric 4-colour Gauss-Seidel, Chebyshev of degree 2 or 3 on Jacobi;
- hierarchy: pdflow's (a thin axis stops, the other goes on coarsening) or stopping when
  either axis stops (a larger coarsest level, factored).

    python scripts/bench_mg_interpolation.py [--dx 0.005] [--t-end 1e-4]
        [-o pdflow-out/bench-mg-interpolation]

Also calibrates on a Q1 Laplacian (plus a small mass) of the same grid. Prints a table.
"""

import argparse
import sys
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SMOOTHERS = ("jacobi0.8", "l1", "gs4", "cheb2", "cheb3")


def flow_system(dx, t_end, out):
    """(A, b, p, nx, ny) of forerunning-injection's last step at t_end, one rank."""
    from mpi4py import MPI
    from pdflow.build import build
    from pdflow.scene import load_scene
    scene = load_scene("forerunning-injection", [
        f"grid.dx={dx}", f"time.t_end={t_end}", "time.dt=auto", "output.times=[]",
        "output.damage_map_times=[]", "output.pressure_map_times=[]"])
    sim = build(scene, MPI.COMM_SELF)
    sim.run(str(out))
    step = sim.model.flow.solver
    indptr, indices, values = step.A.getValuesCSR()
    A = sp.csr_matrix((values, indices, indptr), shape=step.A.getSize())
    nx, ny = sim.model.flow.matrices.da_p.getSizes()
    return A, step._rhs.getArray().copy(), sim.model.flow.p.getArray().copy(), nx, ny


def coarse_points(n):
    points = np.arange(0, n, 2)
    return np.append(points, n - 1) if (n - 1) % 2 else points


def axis_points(n):
    """pdflow's rule: an axis that would keep fewer than 8 nodes is not coarsened."""
    points = coarse_points(n)
    return points if points.size >= 8 else np.arange(n)


def stencil(A, nx, ny):
    """a[dj + 1, di + 1, j, i]: the 9-point stencil of A on the natural ordering."""
    a = np.zeros((3, 3, ny, nx))
    coo = A.tocoo()
    di, dj = coo.col % nx - coo.row % nx, coo.col // nx - coo.row // nx
    a[dj + 1, di + 1, coo.row // nx, coo.row % nx] = coo.data
    return a


def bilinear(nx, ny, px, py):
    def rule(n, points):
        x = np.arange(n, dtype=float)
        index = np.full(n, -1)
        index[points] = np.arange(points.size)
        left = np.maximum.accumulate(index)
        on = index >= 0
        right = np.where(on, left, left + 1)
        span = np.where(on, 1.0, points[np.minimum(right, points.size - 1)] - points[left])
        return left, right, np.where(on, 0.0, (x - points[left]) / span)
    (lx, rx, wx), (ly, ry, wy) = rule(nx, px), rule(ny, py)
    J, I = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
    rows, cols, vals = [], [], []
    for cx, fx in ((lx, 1 - wx), (rx, wx)):
        for cy, fy in ((ly, 1 - wy), (ry, wy)):
            weight = np.outer(fy, fx)
            keep = weight != 0
            rows.append((I + nx * J)[keep])
            cols.append((cx[I] + px.size * cy[J])[keep])
            vals.append(weight[keep])
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(nx * ny, px.size * py.size))


def boxmg(A, nx, ny, px, py):
    """Dendy's black-box interpolation for coarse nodes at px x py."""
    a = stencil(A, nx, ny)
    on_x, on_y = np.zeros(nx, bool), np.zeros(ny, bool)
    on_x[px], on_y[py] = True, True
    cx, cy = np.full(nx, -1), np.full(ny, -1)
    cx[px], cy[py] = np.arange(px.size), np.arange(py.size)
    weights = {}

    def coarse(i, j):
        return cx[i] + px.size * cy[j]

    for j in range(ny):
        for i in range(nx):
            if on_x[i] and on_y[j]:
                weights[i, j] = {coarse(i, j): 1.0}
            elif on_x[i] != on_y[j]:
                s = a[:, :, j, i]
                if not on_x[i]:       # between coarse nodes along x: collapse across in y
                    low, high, centre = s[:, 0].sum(), s[:, 2].sum(), s[:, 1].sum()
                    ends = (coarse(i - 1, j), coarse(i + 1, j))
                else:
                    low, high, centre = s[0, :].sum(), s[2, :].sum(), s[1, :].sum()
                    ends = (coarse(i, j - 1), coarse(i, j + 1))
                weights[i, j] = {} if centre == 0 else \
                    {ends[0]: -low / centre, ends[1]: -high / centre}
    for j in range(ny):
        for i in range(nx):
            if on_x[i] or on_y[j]:
                continue
            s, found = a[:, :, j, i], {}
            for dj in (-1, 0, 1):
                for di in (-1, 0, 1):
                    if (di or dj) and s[dj + 1, di + 1] != 0 and s[1, 1] != 0:
                        for k, w in weights[i + di, j + dj].items():
                            found[k] = found.get(k, 0.0) - s[dj + 1, di + 1] * w / s[1, 1]
            weights[i, j] = found
    rows, cols, vals = zip(*((i + nx * j, k, w) for (i, j), found in weights.items()
                             for k, w in found.items()))
    return sp.csr_matrix((vals, (rows, cols)), shape=(nx * ny, px.size * py.size))


def hierarchy(A, nx, ny, interpolation, semi):
    levels, prolongations = [(A, nx, ny)], []
    while True:
        px, py = axis_points(nx), axis_points(ny)
        if (px.size == nx and py.size == ny) or \
                (not semi and (px.size == nx or py.size == ny)):
            break
        P = bilinear(nx, ny, px, py) if interpolation == "bilinear" else boxmg(A, nx, ny, px, py)
        A, nx, ny = (P.T @ A @ P).tocsr(), px.size, py.size
        prolongations.append(P)
        levels.append((A, nx, ny))
    return levels, prolongations


def smoother(A, nx, ny, kind):
    """(pre, post): x <- smooth(x, r) for one sweep, symmetric pairs for CG."""
    d = A.diagonal()
    if kind in ("jacobi0.8", "l1"):
        inverse = 0.8 / d if kind == "jacobi0.8" else \
            1.0 / np.asarray(abs(A).sum(axis=1)).ravel()
        sweep = lambda x, r: x + inverse * (r - A @ x)      # noqa: E731
        return sweep, sweep
    if kind == "gs4":
        J, I = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
        colour = ((I % 2) + 2 * (J % 2)).ravel()
        sets = [np.flatnonzero(colour == c) for c in range(4)]
        rows = [A[s] for s in sets]

        def sweeps(order):
            def sweep(x, r):
                x = x.copy()
                for c in order:
                    x[sets[c]] += (r[sets[c]] - rows[c] @ x) / d[sets[c]]
                return x
            return sweep
        return sweeps((0, 1, 2, 3)), sweeps((3, 2, 1, 0))
    degree = int(kind[4:])
    v = np.random.default_rng(1).standard_normal(A.shape[0])
    for _ in range(30):
        v = (A @ v) / d
        top = np.linalg.norm(v)
        v /= top
    low, high = 0.1 * top, 1.05 * top
    theta, delta = (high + low) / 2, (high - low) / 2

    def chebyshev(x, r):
        sigma = theta / delta
        rho = 1.0 / sigma
        residual = r - A @ x
        step = residual / d / theta
        for k in range(degree):
            x = x + step
            if k == degree - 1:
                return x
            residual = residual - A @ step
            rho_next = 1.0 / (2.0 * sigma - rho)
            step = rho_next * rho * step + 2.0 * rho_next / delta * (residual / d)
            rho = rho_next
    return chebyshev, chebyshev


def v_cycle(levels, prolongations, kind):
    smoothers = [smoother(A, nx, ny, kind) for A, nx, ny in levels[:-1]]
    coarsest = spla.splu(levels[-1][0].tocsc())

    def cycle(level, r):
        if level == len(levels) - 1:
            return coarsest.solve(r)
        A, (pre, post) = levels[level][0], smoothers[level]
        x = pre(np.zeros_like(r), r)
        x = x + prolongations[level] @ cycle(level + 1, prolongations[level].T @ (r - A @ x))
        return post(x, r)
    return lambda r: cycle(0, r)


def pcg_iterations(A, b, precondition, x, rtol=1e-10, max_it=500):
    r = b - A @ x
    z = precondition(r)
    direction, rz, norm_b = z.copy(), r @ z, np.linalg.norm(b)
    for k in range(1, max_it + 1):
        Ad = A @ direction
        alpha = rz / (direction @ Ad)
        x, r = x + alpha * direction, r - alpha * Ad
        if np.linalg.norm(r) < rtol * norm_b:
            return k
        z = precondition(r)
        rz_next = r @ z
        direction, rz = z + (rz_next / rz) * direction, rz_next
    return max_it


def q1_laplacian(nx, ny, mass):
    K = np.array([[4, -1, -2, -1], [-1, 4, -1, -2], [-2, -1, 4, -1], [-1, -2, -1, 4]]) / 6.0
    M = np.array([[4, 2, 1, 2], [2, 4, 2, 1], [1, 2, 4, 2], [2, 1, 2, 4]]) / 36.0
    J, I = np.meshgrid(np.arange(ny - 1), np.arange(nx - 1), indexing="ij")
    corners = np.stack([I + nx * J, I + 1 + nx * J, I + 1 + nx * (J + 1), I + nx * (J + 1)],
                       -1).reshape(-1, 4)
    E = K + mass * M
    rows = np.repeat(corners, 4, axis=1).ravel()
    cols = np.tile(corners, (1, 4)).ravel()
    return sp.csr_matrix((np.tile(E.ravel(), len(corners)), (rows, cols)),
                         shape=(nx * ny, nx * ny))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dx", type=float, default=0.005)
    parser.add_argument("--t-end", type=float, default=1e-4)
    parser.add_argument("-o", "--output", default="pdflow-out/bench-mg-interpolation")
    args = parser.parse_args()
    out = Path(args.output)
    systems = {"fractured": flow_system(args.dx, args.t_end, out / "fractured"),
               "before the crack": flow_system(args.dx, 2e-6, out / "early")}
    A, b, _, nx, ny = systems["fractured"]
    systems["Q1 Laplacian + 1e-3 mass"] = (q1_laplacian(nx, ny, 1e-3),
                                           np.random.default_rng(2).standard_normal(nx * ny),
                                           None, nx, ny)
    print(f"PCG to rtol 1e-10 from a zero guess (and from p^(n+1) perturbed by 1e-3 where "
          f"there is one), {nx} x {ny} nodes")
    print("| system | interpolation | hierarchy | " + " | ".join(SMOOTHERS) + " |")
    print("|---|---|---|" + "---|" * len(SMOOTHERS))
    rng = np.random.default_rng(0)
    for name, (A, b, p, nx, ny) in systems.items():
        for interpolation in ("bilinear", "boxmg"):
            for semi in (True, False):
                levels, prolongations = hierarchy(A, nx, ny, interpolation, semi)
                cells = []
                for kind in SMOOTHERS:
                    M = v_cycle(levels, prolongations, kind)
                    zero = pcg_iterations(A, b, M, np.zeros_like(b))
                    cell = f"{zero}"
                    if p is not None:
                        near = p * (1.0 + 1e-3 * rng.standard_normal(p.size))
                        cell += f" ({pcg_iterations(A, b, M, near)})"
                    cells.append(cell)
                shape = f"{len(levels)} levels to {levels[-1][1]}x{levels[-1][2]}"
                print(f"| {name} | {interpolation} | {shape} | " + " | ".join(cells) + " |",
                      flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
