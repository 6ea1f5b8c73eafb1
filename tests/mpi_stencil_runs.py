"""The stencil loops over regular runs (pdflow/flow/operator.py) against the general loop,
under any number of ranks.

    mpirun -n N python3 tests/mpi_stencil_runs.py OUT.json

A homogeneous flow system with a crack (a row of elements whose mobility is 10^4 times the
rock's) and a mirror side is built twice under the fused multigrid, with and without
``-flow_stencil_regular_runs``. The stencil products of every level, the preconditioner's
apply and a CG solve are compared; then the crack grows by the incremental update in both
systems and the comparison is repeated. Writes, per layout and state, the share of regular
nodes on the finest level (with and without runs), the largest absolute difference of each
kind of result (the runs compute the same products in the same order: zero) and the two
iteration counts to OUT.json, and the difference the finest product shows when the runs'
diagonal weight is changed by PERTURBATION of itself (the runs are read: not zero). Also,
for every layout of the ranks (two-dimensional ones too), the largest difference between a
patch filled by the ring exchange (operator.RingExchange) and by the DMDA's global-to-local
scatter.
"""

import json
import sys

import numpy as np
from petsc4py import PETSc

from mpi_flow_diffusion import create_dmdas  # noqa: E402
from pdflow import parallel  # noqa: E402
from pdflow.flow.assembly import FlowMatrices, owned_element_ranges, side_nodes  # noqa: E402
from pdflow.flow.operator import LIBRARY, RingExchange  # noqa: E402
from pdflow.flow.theta import ThetaStep  # noqa: E402

SIZES = (121, 61)
STORAGE, MOBILITY, CRACK_MOBILITY = 1e-9, 1e-10, 1e-6
PERTURBATION = 1e-9
OPTIONS = {"pc_type": "mg", "mg_stencil_min_nodes": "0", "mg_coarse_max_nodes": "0",
           "ksp_rtol": "1e-12"}


def crack(flow, end):
    """The crack's elements up to element column ``end``: a row at mid-height."""
    (i0, i1), (j0, j1) = owned_element_ranges(flow.da_p)
    ie, je = np.meshgrid(np.arange(i0, i1), np.arange(j0, j1))
    return (je == SIZES[1] // 2) & (ie < end)


def build(layout, runs):
    """(flow, step) with the crack to a third of the width, the right side prescribed."""
    given = dict(OPTIONS, stencil_regular_runs=str(runs).lower())
    options = PETSc.Options("flow_")
    for key, value in given.items():
        options[key] = value
    da_p, da_u = create_dmdas(*SIZES, proc_sizes=layout)
    (i0, i1), (j0, j1) = owned_element_ranges(da_p)
    shape = (j1 - j0, i1 - i0)
    flow = FlowMatrices(da_p, da_u, 0.01, np.full(shape, STORAGE), np.full(shape, MOBILITY),
                        1.0, mirror={"left": (-1.0, 1.0)})
    flow.update(crack(flow, SIZES[0] // 3), mobility=np.full(shape, CRACK_MOBILITY))
    step = ThetaStep(flow, 0.05, 0.5, dirichlet_rows=side_nodes(da_p, "right"))
    step._build_system()
    for key in given:
        del options[key]
    return flow, step


def grow(flow, step):
    """The crack to two thirds of the width, through the incremental update."""
    grown = crack(flow, 2 * SIZES[0] // 3) & ~crack(flow, SIZES[0] // 3)
    flow.update(grown, mobility=np.full(grown.shape, CRACK_MOBILITY))
    step._build_system()


def largest_difference(a, b):
    a.axpy(-1.0, b)
    return a.norm(PETSc.NormType.INFINITY)


def stencils(step):
    """The finest level's stencil and the coarse levels' (those that have one)."""
    return [step.stencil] + [s for s in step.multigrid.stencils if s is not None]


def product_difference(fast, plain):
    x = fast.ghosted.createGlobalVec()
    x.setRandom()
    y = [x.duplicate(), x.duplicate()]
    fast.mult(x, y[0])
    plain.mult(x, y[1])
    difference = largest_difference(*y)
    for vec in [x] + y:
        vec.destroy()
    return difference


def compare(with_runs, without):
    """{share: regular share of the finest level [with, without], product, apply, solution:
    largest absolute differences, perturbed: the finest product's with the runs' diagonal
    perturbed, iterations: [with, without]}."""
    products = max(product_difference(fast, plain)
                   for fast, plain in zip(stencils(with_runs), stencils(without)))
    common = with_runs.stencil.common
    common[0] *= 1.0 + PERTURBATION
    perturbed = product_difference(with_runs.stencil, without.stencil)
    common[0] /= 1.0 + PERTURBATION
    for step in (with_runs, without):
        step.ksp.setUp()
    b = with_runs.A.createVecLeft()
    b.setRandom()
    y = [b.duplicate(), b.duplicate()]
    for step, out in zip((with_runs, without), y):
        step.ksp.getPC().apply(b, out)
    applied = largest_difference(*y)
    iterations = []
    for step, x in zip((with_runs, without), y):
        x.set(0.0)
        step.ksp.solve(b, x)
        iterations.append(step.ksp.getIterationNumber())
    solution = largest_difference(*y)
    for vec in [b] + y:
        vec.destroy()
    return {"share": [s.stencil.regular_share() for s in (with_runs, without)],
            "product": products, "perturbed": perturbed, "apply": applied,
            "solution": solution,
            "iterations": iterations, "fused_levels": with_runs.vcycle.levels()}


def shares(comm, step):
    """The regular share of the finest level over all ranks (node-weighted)."""
    stencil = step.stencil
    nodes = comm.allreduce(stencil.diag.size)
    return comm.allreduce(stencil.regular_share() * stencil.diag.size) / nodes


def layouts(size):
    """Every (px, py) with px py = size."""
    return [(px, size // px) for px in range(1, size + 1) if size % px == 0]


def ring_difference(layout):
    """Largest difference of the ring exchange's patch and DMDA's local vector, 23 x 17."""
    da = PETSc.DMDA().create(dim=2, sizes=(23, 17), dof=1, stencil_width=1,
                             stencil_type="box", boundary_type=("ghosted", "ghosted"),
                             proc_sizes=layout)
    x = da.createGlobalVec()
    x.setArray(np.random.default_rng(PETSc.COMM_WORLD.getRank()).random(x.getLocalSize()))
    local = da.createLocalVec()
    local.set(0.0)
    da.globalToLocal(x, local)
    ring = RingExchange(da)
    patch = np.zeros(ring.shape).ravel()
    ring.load(x.getArray(readonly=True), patch)
    difference = float(np.abs(patch - local.getArray()).max())
    for obj in (ring, x, local, da):
        obj.destroy()
    return parallel.largest(PETSc.COMM_WORLD.tompi4py(), difference)


def main(out):
    comm = PETSc.COMM_WORLD.tompi4py()
    size = comm.Get_size()
    report = {"size": size, "compiled": LIBRARY is not None, "results": {},
              "ring": {f"{px}x{py}": ring_difference((px, py)) for px, py in layouts(size)}}
    if LIBRARY is not None:
        for layout in ((size, 1), (1, size)):
            systems = [build(layout, runs) for runs in (True, False)]
            steps = [step for _, step in systems]
            for state in ("initial", "grown"):
                if state == "grown":
                    for flow, step in systems:
                        grow(flow, step)
                result = compare(*steps)
                result["share"] = [shares(comm, step) for step in steps]
                report["results"][f"ranks {layout}, {state}"] = result
            for flow, step in systems:
                step.destroy()
                flow.destroy()
    if comm.Get_rank() == 0:
        with open(out, "w") as f:
            json.dump(report, f, indent=1)


if __name__ == "__main__":
    main(sys.argv[1])
