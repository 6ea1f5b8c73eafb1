"""A coupling matrix without its stored zeros, for products over the elements that couple.

The assembled Qt and Qm hold every element's entries in the Q1 pattern, frozen so that a
change of coefficients is a change of values; where alpha = 0 (kgd's impermeable rock) most
of them are zeros, which a product still reads. ``NonzeroParts`` keeps a copy of each
without them, made again when a Biot coefficient changes (``FlowMatrices.coupling_revision``).
"""

import numpy as np
from petsc4py import PETSc

from pdflow import parallel


class NonzeroParts:
    """name -> the nonzero part of that matrix at a coupling revision."""

    def __init__(self):
        self._parts = {}

    def of(self, name, matrix, revision):
        """``matrix``'s nonzero part at ``revision``, made again if it changed since.
        Collective."""
        cached = self._parts.get(name)
        if cached is not None and cached[0] == revision:
            return cached[1]
        self._release(name, matrix)
        part = nonzero_part(matrix)
        self._parts[name] = (revision, part)
        return part

    def _release(self, name, matrix):
        cached = self._parts.pop(name, None)
        if cached is not None and cached[1] is not matrix:
            cached[1].destroy()

    def destroy(self, matrices):
        """Free the copies (``matrices``: name -> the matrix each was made from)."""
        for name in list(self._parts):
            self._release(name, matrices[name])


def nonzero_part(matrix):
    """``matrix`` without its stored zeros, as a new AIJ matrix of the same layout, or
    ``matrix`` itself where no rank holds a zero (collective)."""
    starts, columns, values = matrix.getValuesCSR()
    keep = values != 0.0
    if not parallel.anywhere(matrix.getComm().tompi4py(), bool(not keep.all())):
        return matrix
    rows = np.repeat(np.arange(len(starts) - 1), np.diff(starts))[keep]
    counts = np.bincount(rows, minlength=len(starts) - 1)
    starts = np.concatenate(([0], np.cumsum(counts))).astype(PETSc.IntType)
    return PETSc.Mat().createAIJ(size=matrix.getSizes(),
                                 csr=(starts, columns[keep], values[keep]),
                                 comm=matrix.getComm())
