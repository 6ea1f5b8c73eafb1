"""The flow system matrix as a 9-point stencil: the same numbers as the assembled AIJ
matrix, applied from 40 bytes a point instead of 108.

Every CG iteration multiplies by the system matrix A (and each multigrid V-cycle three times
more on the finest grid); an AIJ row of the Q1 pattern streams 9 values and 9 column
indices. A is symmetric and couples a node only to the 3 x 3 box around it, so its diagonal
and four forward weights a node (east, north, north-east, north-west) hold all of it; the
backward entries of a row are its neighbours' forward weights, which the ghosted copy of the
weight planes supplies at rank boundaries.

The weights are read out of the assembled matrix, not recomputed from the elements, so the
mirror elements, prescribed rows and columns, coefficient updates and scaling of the
assembled system are in them by construction: nine products A v_c with the 0/1 vectors of a
3 x 3 colouring of the nodes (each colour appears once in every 3 x 3 box, so (A v_c)_r is
the one entry of row r in the column of colour c, exactly). The read-out costs nine
products and runs whenever the assembled matrix is rebuilt.

The stencil product runs in C (q1_kernel.c, loaded with the coupling loops by stencil.py);
without the compiled library the caller keeps the AIJ matrix (the numpy version here is the
tests' reference).
"""

from dataclasses import dataclass

import numpy as np
from petsc4py import PETSc

from .assembly import owned_nodes
from .stencil import LIBRARY

# forward neighbours whose weights are stored: east, north, north-east, north-west
FORWARD = ((1, 0), (0, 1), (1, 1), (-1, 1))


@dataclass(frozen=True)
class ElementBlocks:
    """A change of a symmetric Q1-pattern matrix as element blocks: grid indices ``i``,
    ``j`` (m, 4) of each block's four nodes (rows and columns alike) and ``values``
    (m, 4, 4), [a, b] added to the entry (node a, node b). A row that is not the matrix's
    (a prescribed node, a mirror element's corner beyond its side) carries zeros."""
    i: np.ndarray
    j: np.ndarray
    values: np.ndarray


class StencilOperator:
    """y = A x from the stencil weights of an assembled symmetric Q1-pattern matrix A on the
    nodes of ``da`` (dof 1). ``read(A)`` takes the weights (again after A changes);
    ``mult(x, y)`` for global vectors of da's layout; ``as_matrix()`` the same as a PETSc
    (Python shell) matrix."""

    def __init__(self, da, use_compiled=True, share=None):
        self.da = da
        self.library = LIBRARY if use_compiled else None
        self._owner = share is None
        if share is None:
            # One ring of ghost nodes on every side, physical sides included: the loop needs
            # no bounds tests (weights toward a missing neighbour are zero; x there is zero).
            self.ghosted = PETSc.DMDA().create(
                dim=2, sizes=da.getSizes(), dof=1, stencil_width=1, stencil_type="box",
                boundary_type=("ghosted", "ghosted"),
                ownership_ranges=da.getOwnershipRanges(), comm=da.getComm())
            self.x_local = self.ghosted.createLocalVec()
            self.x_local.set(0.0)
        else:
            # another operator's ghosted layout and halo buffer (products run one at a time)
            self.ghosted, self.x_local = share.ghosted, share.x_local
        (xs, xe), (ys, ye) = da.getRanges()
        self.owned_shape = (ye - ys, xe - xs)
        self.ghost_shape = (ye - ys + 2, xe - xs + 2)
        self.diag = np.zeros(self.owned_shape)
        self.forward = np.zeros((len(FORWARD),) + self.ghost_shape)
        self._mat = None

    # ---- the weights -------------------------------------------------------------------

    def read(self, A):
        """Take the diagonal and forward weights of A (collective: nine products)."""
        i, j = owned_nodes(self.da)
        # the colour of every owned node and of its forward neighbours
        own = ((i % 3) + 3 * (j % 3)).astype(np.int8)
        neighbours = [(((i + di) % 3) + 3 * ((j + dj) % 3)).astype(np.int8)
                      for di, dj in FORWARD]
        del i, j
        forward = np.zeros((len(FORWARD),) + self.owned_shape)
        probe, product = A.createVecRight(), A.createVecLeft()
        for c in range(9):
            with probe as p:
                p[:] = (own == c).ravel()
            A.mult(probe, product)
            with product as y:
                values = y.reshape(self.owned_shape)
                for weights, colour in zip(forward, neighbours):
                    np.copyto(weights, values, where=colour == c)
        self.diag[:] = A.getDiagonal(product).getArray().reshape(self.owned_shape)
        probe.destroy()
        product.destroy()
        self._exchange(forward)

    def add(self, blocks):
        """Add a change given as ElementBlocks to the weights of this rank's nodes and of
        its ghost ring: ``blocks`` must hold every rank's change (no communication here);
        entries of other rows are skipped."""
        (gx, gy), _ = self.ghosted.getGhostCorners()
        ny, nx = self.ghost_shape
        rows_i = np.broadcast_to(blocks.i[:, :, None], blocks.values.shape) - gx
        rows_j = np.broadcast_to(blocks.j[:, :, None], blocks.values.shape) - gy
        di = blocks.i[:, None, :] - blocks.i[:, :, None]
        dj = blocks.j[:, None, :] - blocks.j[:, :, None]
        here = (rows_i >= 0) & (rows_i < nx) & (rows_j >= 0) & (rows_j < ny)
        owned = here & (rows_i >= 1) & (rows_i < nx - 1) & (rows_j >= 1) & (rows_j < ny - 1)
        # an entry with a backward offset is its transpose's, a forward weight of the column
        entry = owned & (di == 0) & (dj == 0)
        np.add.at(self.diag, (rows_j[entry] - 1, rows_i[entry] - 1), blocks.values[entry])
        for weights, (oi, oj) in zip(self.forward, FORWARD):
            entry = here & (di == oi) & (dj == oj)
            np.add.at(weights, (rows_j[entry], rows_i[entry]), blocks.values[entry])

    def _exchange(self, forward):
        """The forward weights over the ghosted patch: a neighbour's backward entries."""
        plane_global = self.ghosted.createGlobalVec()
        plane_local = self.ghosted.createLocalVec()
        for k in range(len(FORWARD)):
            with plane_global as g:
                g[:] = forward[k].ravel()
            plane_local.set(0.0)             # the physical ring stays zero
            self.ghosted.globalToLocal(plane_global, plane_local)
            with plane_local as a:
                self.forward[k] = a.reshape(self.ghost_shape)
        plane_global.destroy()
        plane_local.destroy()

    # ---- the product ---------------------------------------------------------------------

    def mult(self, x, y):
        """y = A x for global vectors (collective: one halo exchange of x)."""
        self.ghosted.globalToLocal(x, self.x_local)
        with self.x_local as xl, y as ya:
            if self.library is not None:
                e, n, ne, nw = self.forward
                self.library.q1_stencil_apply(
                    self.owned_shape[1], self.owned_shape[0], self.diag.ctypes.data,
                    e.ctypes.data, n.ctypes.data, ne.ctypes.data, nw.ctypes.data,
                    xl.ctypes.data, ya.ctypes.data)
            else:
                ya[:] = self._apply_numpy(xl.reshape(self.ghost_shape)).ravel()

    def _apply_numpy(self, x):
        """The loop of q1_stencil_apply over whole arrays."""
        ny, nx = self.owned_shape
        centre = (slice(1, ny + 1), slice(1, nx + 1))

        def shifted(array, di, dj):
            return array[1 + dj:ny + 1 + dj, 1 + di:nx + 1 + di]

        y = self.diag * x[centre]
        for (di, dj), w in zip(FORWARD, self.forward):
            y += w[centre] * shifted(x, di, dj) + shifted(w, -di, -dj) * shifted(x, -di, -dj)
        return y

    # ---- as a PETSc matrix ---------------------------------------------------------------

    def as_matrix(self):
        """A PETSc Python (shell) matrix on da's layout whose MatMult is this stencil."""
        if self._mat is None:
            local, total = int(np.prod(self.owned_shape)), int(np.prod(self.da.getSizes()))
            self._mat = PETSc.Mat().createPython(((local, total), (local, total)),
                                                 context=_Shell(self), comm=self.da.getComm())
            self._mat.setOption(PETSc.Mat.Option.SYMMETRIC, True)
            self._mat.setUp()
        return self._mat

    def destroy(self):
        if self._mat is not None:
            self._mat.destroy()
        if self._owner:
            self.x_local.destroy()
            self.ghosted.destroy()


class _Shell:
    """The petsc4py Python-matrix context: MatMult calls the stencil."""

    def __init__(self, operator):
        self.operator = operator

    def mult(self, mat, x, y):
        self.operator.mult(x, y)

    def getDiagonal(self, mat, d):
        """For point Jacobi (the multigrid smoother) once the AIJ matrix is released."""
        with d as a:
            a[:] = self.operator.diag.ravel()
