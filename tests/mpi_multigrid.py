"""The multigrid hierarchy of pdflow.flow.multigrid under any number of ranks.

    mpirun -n N python3 tests/mpi_multigrid.py OUT.json

For grids of odd and even sizes, a thin column and both rank layouts, builds the hierarchy
and checks that each level's interpolation reproduces a bilinear field exactly (the coarse
nodes sit on fine nodes, so bilinear interpolation is exact for a + b x + c y + d x y).
Writes the level sizes and the largest interpolation error of each case to OUT.json.
"""

import json
import sys

import numpy as np
from petsc4py import PETSc

from pdflow.flow.multigrid import hierarchy

CASES = {"37x23": (37, 23), "36x24": (36, 24), "column 3x70": (3, 70), "17x17": (17, 17)}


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
    levels, interpolations, positions = hierarchy(da)
    errors = []
    for l, P in enumerate(interpolations, start=1):
        coarse, fine = fill(levels[l - 1], positions[l - 1]), fill(levels[l], positions[l])
        result = fine.duplicate()
        P.mult(coarse, result)
        result.axpy(-1.0, fine)
        errors.append(result.norm(PETSc.NormType.INFINITY) / fine.norm(PETSc.NormType.INFINITY))
    return {"levels": [list(level.getSizes()) for level in levels],
            "max_error": max(errors) if errors else 0.0}


def main(out):
    comm = PETSc.COMM_WORLD
    size = comm.getSize()
    report = {"size": size, "results": {}}
    for name, sizes in CASES.items():
        for layout in ((size, 1), (1, size)):
            report["results"][f"{name} ranks {layout}"] = check(sizes, layout)
    if comm.getRank() == 0:
        with open(out, "w") as f:
            json.dump(report, f, indent=1)


if __name__ == "__main__":
    main(sys.argv[1])
