"""pdflow's compiled block IC (pdflow/flow/block_ic.py) against PETSc's ICC on one rank: the
factorisation (what a fractured run pays every step) and the apply (what CG pays every
iteration), on a flow system's 9-point matrix with a crack's row of elements 1e4 times more
conductive, each checked against the other first.

    python scripts/bench_block_ic.py [--nodes NX NY] [--levels 0 1] [--pairs 201]

Prints a table for docs/performance.md: medians of the times and of their ratio over pairs of
calls, the two taking turns call by call (the machine's load changes within seconds).
"""

import argparse
import sys
import time

import numpy as np
import petsc4py

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

from pdflow.flow import block_ic  # noqa: E402
from pdflow.flow.solver_options import PREFIX  # noqa: E402

# the Q1 conductivity of a unit square element (node order counter-clockwise)
Q1_MOBILITY = np.array([[4, -1, -2, -1], [-1, 4, -1, -2],
                        [-2, -1, 4, -1], [-1, -2, -1, 4]]) / 6.0


def flow_matrix(nx, ny, seed=0):
    """Lumped storage plus Q1 conductivity of random element mobilities, assembled as COO."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1))
    first = (j * nx + i).ravel()
    corners = np.stack([first, first + 1, first + nx + 1, first + nx], axis=1)
    mobility = rng.uniform(0.5, 2.0, len(first)) * np.where(j.ravel() == ny // 2, 1e4, 1.0)
    rows = np.repeat(corners, 4, axis=1).ravel()
    cols = np.tile(corners, (1, 4)).ravel()
    values = (mobility[:, None, None] * Q1_MOBILITY[None]).ravel()
    n = nx * ny
    rows = np.concatenate([rows, np.arange(n)])
    cols = np.concatenate([cols, np.arange(n)])
    values = np.concatenate([values, rng.uniform(0.05, 0.1, n)])
    order = np.lexsort((cols, rows))
    rows, cols, values = rows[order], cols[order], values[order]
    keep = np.ones(len(rows), bool)
    keep[1:] = (rows[1:] != rows[:-1]) | (cols[1:] != cols[:-1])
    summed = np.add.reduceat(values, np.flatnonzero(keep))
    ptr = np.concatenate([[0], np.cumsum(np.bincount(rows[keep], minlength=n))])
    return PETSc.Mat().createAIJ([n, n], csr=(ptr.astype(PETSc.IntType),
                                              cols[keep].astype(PETSc.IntType), summed),
                                 comm=PETSc.COMM_SELF)


def paired_ms(first, second, pairs):
    """Medians of the two functions' times [ms] and of their ratio second / first, called
    in turn ``pairs`` times: a pair sees the same machine, whatever its load does between
    pairs."""
    times = np.zeros((pairs, 2))
    for k in range(pairs):
        for column, function in enumerate((first, second)):
            start = time.perf_counter()
            function()
            times[k, column] = (time.perf_counter() - start) * 1e3
    return np.median(times[:, 0]), np.median(times[:, 1]), np.median(times[:, 1] / times[:, 0])


def measure(A, levels, pairs):
    PETSc.Options(PREFIX)["sub_pc_factor_levels"] = str(levels)
    compiled = PETSc.PC().create(comm=PETSc.COMM_SELF)
    blocks = block_ic.install(compiled)
    PETSc.Options(PREFIX).delValue("sub_pc_factor_levels")
    compiled.setOperators(A, A)
    petsc = PETSc.PC().create(comm=PETSc.COMM_SELF)
    petsc.setType("icc")
    petsc.setFactorLevels(levels)
    petsc.setOperators(A, A)
    compiled.setUp()
    petsc.setUp()
    b, y, z = A.createVecLeft(), A.createVecLeft(), A.createVecLeft()
    b.setRandom()
    compiled.apply(b, y)
    petsc.apply(b, z)
    difference = (y - z).norm() / z.norm()

    def petsc_factor():
        A.shift(1e-300)             # a new matrix state: PETSc factors again
        petsc.setUp()

    factor = paired_ms(lambda: blocks.setUp(compiled), petsc_factor, pairs)
    apply = paired_ms(lambda: compiled.apply(b, y), lambda: petsc.apply(b, z), pairs)
    blocks.release()
    return factor, apply, difference


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--nodes", type=int, nargs=2, default=[201, 401])
    parser.add_argument("--levels", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--pairs", type=int, default=201)
    args = parser.parse_args(argv)
    if block_ic.LIBRARY is None:
        sys.exit(f"bench_block_ic: {block_ic.NATIVE.reason}")
    A = flow_matrix(*args.nodes)
    print(f"{args.nodes[0]} x {args.nodes[1]} nodes, medians of {args.pairs} pairs, ms\n")
    print("| ICC level | compiled factorisation | PETSc factorisation | PETSc / compiled | "
          "compiled apply | PETSc apply | PETSc / compiled | applies differ by |")
    print("|---|---|---|---|---|---|---|---|")
    for levels in args.levels:
        (cf, pf, fr), (ca, pa, ar), difference = measure(A, levels, args.pairs)
        print(f"| {levels} | {cf:.3f} | {pf:.3f} | {fr:.2f} | {ca:.3f} | {pa:.3f} | {ar:.2f} | "
              f"{difference:.1e} |")


if __name__ == "__main__":
    main()
