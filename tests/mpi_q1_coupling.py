"""The matrix-free Q1 products against the assembled matrices, on any number of ranks:
``mpirun -n N python mpi_q1_coupling.py OUT.json`` writes, for each set of mirror sides, the
largest difference, relative to the largest value, of Qt du and Q p (pdflow.flow.stencil)
against the assembled Qt, and of the flow system's stencil product (pdflow.flow.operator)
against the assembled system matrix (heterogeneous coefficients, prescribed rows on two
sides), for the compiled loops and for their numpy version."""

import json
import sys

import petsc4py

petsc4py.init(sys.argv[:1])
import numpy as np  # noqa: E402
from petsc4py import PETSc  # noqa: E402

from mpi_flow_diffusion import create_dmdas, set_nodal  # noqa: E402
from pdflow.flow.assembly import FlowMatrices, owned_element_ranges, owned_nodes  # noqa: E402
from pdflow.flow.assembly import side_nodes  # noqa: E402
from pdflow.flow.operator import StencilOperator  # noqa: E402
from pdflow.flow.stencil import LIBRARY  # noqa: E402
from pdflow.flow.theta import ThetaStep  # noqa: E402

ROLLER = {"left": (-1.0, 1.0), "right": (-1.0, 1.0), "bottom": (1.0, -1.0), "top": (1.0, -1.0)}
MIRRORS = {
    "none": {},
    "rollers": ROLLER,
    "clamped bottom, roller left": {"bottom": (-1.0, -1.0), "left": (-1.0, 1.0)},
    "clamped all": {side: (-1.0, -1.0) for side in ROLLER},
}


def relative_difference(a, b):
    scale = max(a.norm(PETSc.NormType.INFINITY), 1e-300)
    d = a.copy()
    d.axpy(-1.0, b)
    return d.norm(PETSc.NormType.INFINITY) / scale


def compare(mirror, nx=13, ny=11, dx=0.01):
    da_p, da_u = create_dmdas(nx, ny)
    (i0, i1), (j0, j1) = owned_element_ranges(da_p)
    ie, je = np.meshgrid(np.arange(i0, i1), np.arange(j0, j1))
    biot = 0.5 + 0.4 * np.sin(ie + 3.0 * je)          # from global indices: layout-free
    momentum = 1.0 - 0.3 * np.cos(2.0 * ie - je)
    assembled = FlowMatrices(da_p, da_u, dx, 1e-9, 1e-10, biot, mirror=mirror,
                             momentum_biot=momentum, assembled_coupling=True)
    stencil = FlowMatrices(da_p, da_u, dx, 1e-9, 1e-10, biot, mirror=mirror,
                           momentum_biot=momentum)
    i, j = owned_nodes(da_u)
    du = da_u.createGlobalVec()
    set_nodal(da_u, du, np.stack([np.sin(0.7 * i + 0.3 * j), np.cos(0.4 * i - 0.9 * j)], -1))
    p = da_p.createGlobalVec()
    set_nodal(da_p, p, 1e5 * (1.0 + np.sin(0.5 * i) * np.cos(0.8 * j)))
    out = {}
    for variant in ("compiled", "numpy"):
        if variant == "compiled" and LIBRARY is None:
            continue
        stencil.coupling.library = LIBRARY if variant == "compiled" else None
        flow_a, flow_s = da_p.createGlobalVec(), da_p.createGlobalVec()
        assembled.divergence(du, flow_a)
        stencil.divergence(du, flow_s)
        force_a, force_s = da_u.createGlobalVec(), da_u.createGlobalVec()
        assembled.pressure_force(p, force_a)
        stencil.pressure_force(p, force_s)
        out[variant] = {"divergence": relative_difference(flow_a, flow_s),
                        "pressure_force": relative_difference(force_a, force_s)}
    return out


def compare_operator(mirror, nx=13, ny=11, dx=0.01):
    """The stencil product of the theta step's system matrix against its AIJ product."""
    da_p, da_u = create_dmdas(nx, ny)
    (i0, i1), (j0, j1) = owned_element_ranges(da_p)
    ie, je = np.meshgrid(np.arange(i0, i1), np.arange(j0, j1))
    storage = 1e-9 * (1.0 + 0.5 * np.sin(ie + 2.0 * je))
    mobility = 1e-10 * (1.0 + 0.9 * np.cos(3.0 * ie - je))
    flow = FlowMatrices(da_p, da_u, dx, storage, mobility, 1.0, mirror=mirror)
    rows = np.unique(np.concatenate([side_nodes(da_p, "right"), side_nodes(da_p, "top")]))
    step = ThetaStep(flow, 0.05, 0.5, dirichlet_rows=rows, dirichlet_values=1e5)
    i, j = owned_nodes(da_p)
    x = da_p.createGlobalVec()
    set_nodal(da_p, x, 1.0 + np.sin(0.9 * i + 0.4 * j) * np.cos(0.3 * i - 1.1 * j))
    reference, result = x.duplicate(), x.duplicate()
    step.A.mult(x, reference)
    out = {}
    for variant in ("compiled", "numpy"):
        if variant == "compiled" and LIBRARY is None:
            continue
        operator = StencilOperator(da_p, use_compiled=variant == "compiled")
        operator.read(step.A)
        operator.mult(x, result)
        out[variant] = relative_difference(reference, result)
        operator.destroy()
    return out


def main(path):
    results = {name: compare(mirror) for name, mirror in MIRRORS.items()}
    for name, mirror in MIRRORS.items():
        for variant, difference in compare_operator(mirror).items():
            results[name][variant]["system_operator"] = difference
    if PETSc.COMM_WORLD.getRank() == 0:
        with open(path, "w") as f:
            json.dump({"size": PETSc.COMM_WORLD.getSize(), "compiled": LIBRARY is not None,
                       "results": results}, f)


if __name__ == "__main__":
    main(sys.argv[1])
