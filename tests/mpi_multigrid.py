"""The multigrid hierarchy of pdflow.flow.multigrid under any number of ranks.

    mpirun -n N python3 tests/mpi_multigrid.py OUT.json

For grids of odd and even sizes, a thin column and both rank layouts, builds the hierarchy
and checks that each level's interpolation reproduces a bilinear field exactly (the coarse
nodes sit on fine nodes, so bilinear interpolation is exact for a + b x + c y + d x y), and
that the stencil of each Galerkin coarse operator of a heterogeneous flow system applies it
as the AIJ matrix does (P^T A P must stay within the 3 x 3 pattern the stencil reads). These
grids are far below STENCIL_MIN_NODES, so the multigrid is built with stencils on every
coarse level above the coarsest; the same check is then run once more after one stencil
weight (on the last rank) is changed, which it must detect. Then a flow system under
multigrid takes random coefficient changes incrementally (``ThetaStep._apply_change``): its
A, coarse operators and stencils against a rebuild.
Writes the level sizes, the number of coarse levels with a stencil and the largest errors
of each case to OUT.json.
"""

import json
import sys

import numpy as np
from petsc4py import PETSc

from mpi_flow_diffusion import create_dmdas  # noqa: E402
from pdflow.flow.assembly import FlowMatrices, owned_element_ranges, side_nodes  # noqa: E402
from pdflow.flow.multigrid import FlowMultigrid, hierarchy  # noqa: E402
from pdflow.flow.stencil import LIBRARY  # noqa: E402
from pdflow.flow.theta import ThetaStep  # noqa: E402

CASES = {"37x23": (37, 23), "36x24": (36, 24), "column 3x70": (3, 70), "17x17": (17, 17)}
#: the relative change of the one stencil weight the check must detect
PERTURBATION = 1e-9


def bilinear(x, y):
    return 1.0 + 2.0 * x - 3.0 * y + 0.25 * x * y


def fill(da, positions):
    """A global Vec of da with the bilinear field at node positions (X[i], Y[j])."""
    (xs, xe), (ys, ye) = da.getRanges()
    x, y = np.meshgrid(positions[0][xs:xe], positions[1][ys:ye])
    vec = da.createGlobalVec()
    with vec as a:
        a[:] = bilinear(x, y).ravel()
    return vec


def check(sizes, proc_sizes):
    da = PETSc.DMDA().create(dim=2, sizes=sizes, dof=1, stencil_width=1,
                             stencil_type="box", proc_sizes=proc_sizes)
    levels, interpolations, positions, _ = hierarchy(da)
    errors = []
    for l, P in enumerate(interpolations, start=1):
        coarse, fine = fill(levels[l - 1], positions[l - 1]), fill(levels[l], positions[l])
        result = fine.duplicate()
        P.mult(coarse, result)
        result.axpy(-1.0, fine)
        errors.append(result.norm(PETSc.NormType.INFINITY) / fine.norm(PETSc.NormType.INFINITY))
    return {"levels": [list(level.getSizes()) for level in levels],
            "max_error": max(errors) if errors else 0.0,
            "coarse_stencils": coarse_stencils(sizes, proc_sizes)}


def heterogeneous_system(sizes, proc_sizes, dx):
    """(FlowMatrices of smoothly varying storage and mobility with a mirror side, the
    ThetaStep on them with the opposite side prescribed)."""
    da_p, da_u = create_dmdas(*sizes, proc_sizes=proc_sizes)
    (i0, i1), (j0, j1) = owned_element_ranges(da_p)
    ie, je = np.meshgrid(np.arange(i0, i1), np.arange(j0, j1))
    flow = FlowMatrices(da_p, da_u, dx, 1e-9 * (1.0 + 0.5 * np.sin(ie + 2.0 * je)),
                        1e-10 * (1.0 + 0.9 * np.cos(3.0 * ie - je)), 1.0,
                        mirror={"left": (-1.0, 1.0)})
    return flow, ThetaStep(flow, 0.05, 0.5, dirichlet_rows=side_nodes(da_p, "right"))


def coarse_stencils(sizes, proc_sizes, dx=0.01):
    """{levels: coarse levels with a stencil, error: largest relative difference of stencil
    and AIJ products over them, perturbed_error: the same after one weight is changed}, or
    None where the layout leaves a rank fewer nodes than the solid's ghost width (2)."""
    if any(n // p < 2 for n, p in zip(sizes, proc_sizes)):
        return None
    flow, step = heterogeneous_system(sizes, proc_sizes, dx)
    da_p = flow.da_p
    multigrid = FlowMultigrid(da_p, stencil_min_nodes=0)
    multigrid.update(step.A)
    with_stencil = [l for l, stencil in enumerate(multigrid.stencils) if stencil is not None]
    result = {"levels": len(with_stencil), "error": stencil_error(multigrid)}
    if with_stencil:
        stencil = multigrid.stencils[with_stencil[0]]
        if PETSc.COMM_WORLD.getRank() == PETSc.COMM_WORLD.getSize() - 1:
            stencil.diag[0, 0] *= 1.0 + PERTURBATION
        result["perturbed_error"] = stencil_error(multigrid)
    multigrid.destroy()
    step.destroy()
    flow.destroy()
    return result


def stencil_error(multigrid):
    """Largest relative difference of stencil and AIJ products over the coarse levels with
    a stencil (0 if none has one)."""
    worst = 0.0
    for stencil, coarse in zip(multigrid.stencils, multigrid.coarse_operators):
        if stencil is None:
            continue
        x = coarse.createVecRight()
        x.setRandom()
        expected, result = coarse.createVecLeft(), coarse.createVecLeft()
        coarse.mult(x, expected)
        stencil.mult(x, result)
        result.axpy(-1.0, expected)
        worst = max(worst, result.norm(PETSc.NormType.INFINITY) /
                    expected.norm(PETSc.NormType.INFINITY))
        for vec in (x, expected, result):
            vec.destroy()
    return worst


UPDATES = 6


def incremental_system(sizes, proc_sizes, dx=0.01):
    """{a: the incrementally updated A against a rebuilt one, coarse: the same for the
    coarse operators, stencils: the stencils' products against their AIJ matrices} as the
    largest relative differences, after UPDATES random changes of storage and mobility (the
    mirror side's elements and the prescribed side's among them) applied by a ThetaStep
    under multigrid with stencils on every level; None where a rank would own fewer than
    two node rows."""
    if any(n // p < 2 for n, p in zip(sizes, proc_sizes)):
        return None
    options = PETSc.Options("flow_")
    options["pc_type"], options["mg_stencil_min_nodes"] = "mg", "0"
    flow, step = heterogeneous_system(sizes, proc_sizes, dx)
    del options["pc_type"], options["mg_stencil_min_nodes"]
    rng = np.random.default_rng(7 + 100 * PETSc.COMM_WORLD.getRank())
    for _ in range(UPDATES):
        changed = rng.random(flow.element_shape) < 0.2
        flow.update(changed, storage=1e-9 * rng.uniform(0.5, 2.0, changed.shape),
                    mobility=1e-10 * 10.0 ** rng.uniform(-1.0, 4.0, changed.shape))
        step._build_system()
    operators = [step.A] + step.multigrid.coarse_operators
    kept = [op.copy() for op in operators]
    stencils = stencil_error(step.multigrid)
    x, expected, result = step.A.createVecRight(), step.A.createVecLeft(), \
        step.A.createVecLeft()
    x.setRandom()
    step.A.mult(x, expected)
    step.stencil.mult(x, result)
    result.axpy(-1.0, expected)
    stencils = max(stencils, result.norm(PETSc.NormType.INFINITY) /
                   expected.norm(PETSc.NormType.INFINITY))
    step._built_revision = None                       # a full rebuild
    step._build_system()
    errors = []
    for old, new in zip(kept, operators):
        old.axpy(-1.0, new)
        errors.append(old.norm(PETSc.NormType.INFINITY) / new.norm(PETSc.NormType.INFINITY))
        old.destroy()
    for vec in (x, expected, result):
        vec.destroy()
    step.destroy()
    flow.destroy()
    return {"a": errors[0], "coarse": max(errors[1:], default=0.0), "stencils": stencils}


def main(out):
    comm = PETSc.COMM_WORLD
    size = comm.getSize()
    report = {"size": size, "compiled": LIBRARY is not None, "results": {}}
    for name, sizes in CASES.items():
        for layout in ((size, 1), (1, size)):
            report["results"][f"{name} ranks {layout}"] = check(sizes, layout)
            report["results"][f"{name} ranks {layout}"]["incremental"] = \
                incremental_system(sizes, layout)
    if comm.getRank() == 0:
        with open(out, "w") as f:
            json.dump(report, f, indent=1)


if __name__ == "__main__":
    main(sys.argv[1])
