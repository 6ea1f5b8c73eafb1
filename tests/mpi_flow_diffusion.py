"""Flow problems run serially by the tests and under mpirun by test_flow_assembly.py.

1. The 1D diffusion strip: nodes x in [0, L] (x measured from the first node column),
   p = 0 at x = L, impermeable elsewhere, initial p = p0 (1 - x^2/L^2), against its
   Fourier series.
2. A coupled 2D problem that touches every term: heterogeneous coefficients, prescribed
   nonzero pressure, a side flux, two point sources, a displacement increment through Q^T
   and a mid-run update of a band of elements ("a crack").

    mpirun -n N python3 tests/mpi_flow_diffusion.py OUT.npz [PETSc options]

writes the pressures (natural ordering, [i, j]) to OUT.npz and prints one line per run.
"""

import sys

import numpy as np
import petsc4py

if __name__ == "__main__":
    petsc4py.init(sys.argv)
from petsc4py import PETSc  # noqa: E402

from pdflow.flow.assembly import (  # noqa: E402
    FlowMatrices, owned_element_ranges, owned_nodes, side_nodes)
from pdflow.flow.loads import add_point_source, add_side_flux  # noqa: E402
from pdflow.flow.solver_options import install_flow_options  # noqa: E402
from pdflow.flow.theta import ThetaStep  # noqa: E402

install_flow_options({})      # the defaults the build step installs for a run

STRIP = dict(length=1.0, storage=1e-9, mobility=1e-9, p0=1e6, t_end=0.4)


def create_dmdas(nx, ny, proc_sizes=None):
    """The two DMDAs as the grid module makes them: u wider and ghosted, p on the same
    ownership ranges."""
    da_u = PETSc.DMDA().create(dim=2, sizes=(nx, ny), dof=2, stencil_width=2,
                               stencil_type="box", boundary_type=("ghosted", "ghosted"),
                               proc_sizes=proc_sizes)
    da_p = PETSc.DMDA().create(dim=2, sizes=(nx, ny), dof=1, stencil_width=1,
                               stencil_type="box",
                               ownership_ranges=da_u.getOwnershipRanges())
    return da_p, da_u


def set_nodal(da, vec, values):
    """vec = values (array over the owned nodes, indexed [j - ys, i - xs])."""
    (xs, xe), (ys, ye) = da.getRanges()
    da.getVecArray(vec)[xs:xe, ys:ye] = np.swapaxes(np.asarray(values), 0, 1)


def natural(da, vec):
    """The whole field as an (nx, ny) array on rank 0 (None elsewhere)."""
    nat = da.createNaturalVec()
    da.globalToNatural(vec, nat)
    scatter, seq = PETSc.Scatter.toZero(nat)
    scatter.scatter(nat, seq, addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
    nx, ny = da.getSizes()
    if da.getComm().getRank() == 0:
        return seq.getArray().reshape(ny, nx).T.copy()
    return None


def strip_exact(x, t, terms=100):
    """p(x, t) = sum_n a_n cos(l_n x) exp(-c l_n^2 t), l_n = (2n+1) pi / (2L), c = k/(mu s),
    a_n = 4 p0 (-1)^n / (L^3 l_n^3): the Fourier cosine series of p0 (1 - x^2/L^2)."""
    length, p0 = STRIP["length"], STRIP["p0"]
    c = STRIP["mobility"] / STRIP["storage"]
    n = np.arange(terms)
    lam = (2 * n + 1) * np.pi / (2 * length)
    a = 4 * p0 * (-1.0) ** n / (length ** 3 * lam ** 3)
    x = np.asarray(x, dtype=float)
    return (a * np.cos(lam * x[..., None]) * np.exp(-c * lam ** 2 * t)).sum(axis=-1)


def run_strip(theta, n_steps, nx=201, ny=2):
    """Step the strip to t_end; returns (max |p - p_exact| / p0, natural p, iterations)."""
    length, p0, t_end = STRIP["length"], STRIP["p0"], STRIP["t_end"]
    dx = length / (nx - 1)
    da_p, da_u = create_dmdas(nx, ny)
    flow = FlowMatrices(da_p, da_u, dx, STRIP["storage"], STRIP["mobility"], 0.0)
    solver = ThetaStep(flow, t_end / n_steps, theta,
                       dirichlet_rows=side_nodes(da_p, "right"), dirichlet_values=0.0)
    x = owned_nodes(da_p)[0] * dx
    p, exact = da_p.createGlobalVec(), da_p.createGlobalVec()
    set_nodal(da_p, p, p0 * (1.0 - (x / length) ** 2))
    for _ in range(n_steps):
        solver.step(p)
    set_nodal(da_p, exact, strip_exact(x, t_end))
    exact.axpy(-1.0, p)
    error = exact.norm(PETSc.NormType.INFINITY) / p0
    return error, natural(da_p, p), solver


def run_coupled(proc_sizes=None, n_steps=6, nx=16, ny=14):
    """The coupled 2D problem; returns (natural p, solver)."""
    dx, dt = 0.01, 0.01
    da_p, da_u = create_dmdas(nx, ny, proc_sizes)
    # coefficients from global element indices, so they do not depend on the layout
    (i0, i1), (j0, j1) = owned_element_ranges(da_p)
    ie, je = np.meshgrid(np.arange(i0, i1), np.arange(j0, j1))
    storage = 1e-9 * (1.0 + 0.5 * np.sin(ie + 2.0 * je))
    mobility = 1e-10 * (1.0 + 0.9 * np.cos(3.0 * ie - je))
    biot = 0.8 + 0.1 * np.sin(ie * je)
    flow = FlowMatrices(da_p, da_u, dx, storage, mobility, biot)
    solver = ThetaStep(flow, dt, 0.5, dirichlet_rows=side_nodes(da_p, "right"),
                       dirichlet_values=1e5)
    q = da_p.createGlobalVec()
    add_side_flux(q, da_p, dx, "bottom", 1e-6 * (1.0 + np.arange(nx - 1) / nx))
    add_point_source(q, da_p, dx, (0.0, 0.0), (0.0, 0.0), 1e-7, "nearest")
    add_point_source(q, da_p, dx, (0.0, 0.0), (0.063, 0.071), 2e-7, "bilinear")
    i, j = owned_nodes(da_u)
    x, y = (i + 0.5) * dx, (j + 0.5) * dx
    u_prev, u_now = da_u.createGlobalVec(), da_u.createGlobalVec()
    set_nodal(da_u, u_now, np.stack([1e-4 * x * y, -2e-5 * np.sin(20.0 * x)], axis=-1))
    p = da_p.createGlobalVec()
    set_nodal(da_p, p, 1e5 * np.ones_like(x))
    for n in range(n_steps):
        if n == n_steps // 2:
            crack = je == ny // 2
            flow.update(crack, storage=1.0 / 2.2e9, mobility=1e3 * mobility, biot=1.0)
        solver.step(p, q, u_now, u_prev)
    return natural(da_p, p), solver


def main(out):
    comm = PETSc.COMM_WORLD
    size = comm.getSize()
    results, lines = {}, []
    error, results["strip"], strip = run_strip(0.5, 16)
    lines.append(f"strip theta=0.5 dt=T/16: max error/p0 {error:.3e}, "
                 f"KSP {strip.ksp.getType()}/{strip.pc_name()} "
                 f"rtol {strip.ksp.getTolerances()[0]:g}, "
                 f"{strip.total_iterations} iterations over 16 steps, last {strip.reason}")
    for name, layout in (("coupled_x", (size, 1)), ("coupled_y", (1, size))):
        results[name], coupled = run_coupled(layout)
        lines.append(f"{name} ranks {layout}: {coupled.total_iterations} iterations, "
                     f"last {coupled.reason}")
    if comm.getRank() == 0:
        np.savez(out, **results)
        print(f"size {size}: " + "; ".join(lines), flush=True)


if __name__ == "__main__":
    main(sys.argv[1])
