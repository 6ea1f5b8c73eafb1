"""Write known fields from a PETSc DMDA decomposition; run under mpirun by test_fields_io.py.

usage: mpi_fields_writer.py OUT_DIR [--gather] [--top-row-alone]

--gather         force the gather-to-rank-0 path instead of MPI-IO
--top-row-alone  (2 ranks) split y so that rank 1 owns only the top node row
                 and hence no elements
"""

import sys

import numpy as np

NX, NY = 11, 7
DX = 0.25
ORIGIN = (1.0, -2.0)
TIMES = (0.0, 0.5)


def pressure(i, j, t):
    """Distinct at every node and step, so a misplaced value cannot go unnoticed."""
    return i + 100.0 * j + 1000.0 * t


def displacement(i, j, t):
    return np.stack([np.sin(i + 0.1 * j) + t, np.cos(j - 0.3 * i) - t], axis=-1)


def main(argv):
    from mpi4py import MPI

    from pdflow.io.fields import FieldWriter

    import petsc4py
    petsc4py.init(argv)
    from petsc4py import PETSc

    out_dir = argv[1]
    split = {}
    if "--top-row-alone" in argv:
        split = dict(proc_sizes=(1, 2), ownership_ranges=((NX,), (NY - 1, 1)))
    da = PETSc.DMDA().create(dim=2, sizes=(NX, NY), dof=1, stencil_width=1, **split)
    (xs, xe), (ys, ye) = da.getRanges()
    j, i = np.mgrid[ys:ye, xs:xe]

    use_mpio = False if "--gather" in argv else None
    with FieldWriter(MPI.COMM_WORLD, f"{out_dir}/fields.h5", NX, NY, DX, ORIGIN,
                     (xs, xe, ys, ye), use_mpio=use_mpio) as writer:
        for t in TIMES:
            writer.write(t, {"p": pressure(i, j, t), "u": displacement(i, j, t)})
    blocks = MPI.COMM_WORLD.gather((xs, xe, ys, ye), root=0)
    if MPI.COMM_WORLD.rank == 0:
        print(f"{len(blocks)} rank(s), node blocks (xs, xe, ys, ye): {blocks}")


if __name__ == "__main__":
    main(sys.argv)
