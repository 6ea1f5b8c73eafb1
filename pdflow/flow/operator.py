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

In a homogeneous region every node has the same nine weights. A node whose nine weights equal
the most common ones bit for bit is regular, and each row keeps up to RUNS_PER_ROW intervals
of regular nodes (``runs``), found again where ``add`` changed weights; over them the loop
reads the common weights instead of the weight planes (16 bytes a node instead of 56), with
the same products in the same order, so the result is the same to the bit.

The stencil loops run in C (mg_kernel.c, with the multigrid's fused cycle, vcycle.py);
without the compiled library the caller keeps the AIJ matrix (the numpy version here is the
tests' reference).
"""

import ctypes
import sysconfig
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from petsc4py import PETSc

from pdflow import native, parallel

from .assembly import owned_nodes

LIBRARY_PATH = Path(__file__).with_name("_mg_kernel" + sysconfig.get_config_var("EXT_SUFFIX"))
SOURCE_PATH = Path(__file__).with_name("mg_kernel.c")

_n, _p, _d = ctypes.c_ssize_t, ctypes.c_void_p, ctypes.c_double
_WEIGHTS = [_n, _n] + [_p] * 5 + [_p, _p, _n]        # sizes, diag and planes, c, runs, K
SIGNATURES = {
    "mg_apply": (None, _WEIGHTS + [_p, _p]),
    "mg_down": (None, _WEIGHTS + [_d] + [_p] * 4),
    "mg_post": (None, _WEIGHTS + [_d] + [_p] * 4 + [_n]),
    "mg_restrict": (None, [_n, _n] + [_p] * 7 + [_n, _p, _n]),
    "mg_interpolate": (None, [_n, _n] + [_p] * 7 + [_n, _p, _n]),
}
# the cycle's single-precision loops take the same arguments (pointers to float)
SIGNATURES.update({f"{name}_single": SIGNATURES[name]
                   for name in ("mg_down", "mg_post", "mg_restrict", "mg_interpolate")})
SIGNATURES["mg_post_single_out"] = SIGNATURES["mg_post"]


def load(path=LIBRARY_PATH, source=SOURCE_PATH):
    """The stencil loops at ``path`` as a native.NativeLibrary (the library, or why not)."""
    return native.load("compiled stencil loops", path, source, "mg", SIGNATURES)


NATIVE = load()
LIBRARY = NATIVE.library

# A row's intervals of regular nodes: a crack or a side crosses a row a few times; a row
# with more keeps its longest (the others take the general loop, which is right anywhere).
RUNS_PER_ROW = 8
# The common weights are the most frequent among at most this many nodes, evenly spaced.
SAMPLE_NODES = 4096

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


def ghosted_layout(da):
    """A DMDA of da's nodes and ownership with one ghost ring on every side, physical sides
    included (left zero there): the loops need no bounds tests (weights toward a missing
    neighbour are zero, and so is x there)."""
    return PETSc.DMDA().create(dim=2, sizes=da.getSizes(), dof=1, stencil_width=1,
                               stencil_type="box", boundary_type=("ghosted", "ghosted"),
                               ownership_ranges=da.getOwnershipRanges(), comm=da.getComm())


class RingExchange:
    """The halo exchange of a ghosted patch (a level's owned nodes and one ring, as flat
    arrays of row length nxo + 2): the ring's nodes that other ranks own, from their
    patches, in place (a PetscSF of the ring alone; DMLocalToLocal copies the whole patch).
    Nothing moves on one rank; the ring beyond a physical side is never written."""

    def __init__(self, layout):
        (xs, xe), (ys, ye) = layout.getRanges()
        nx, ny = layout.getSizes()[:2]
        widths = [np.asarray(r) for r in layout.getOwnershipRanges()[:2]]
        starts = [np.concatenate([[0], np.cumsum(w)]) for w in widths]
        self.shape = (ye - ys + 2, xe - xs + 2)
        self.sf = None
        if layout.getComm().getSize() == 1:
            return
        gj, gi = np.meshgrid(np.arange(ys - 1, ye + 1), np.arange(xs - 1, xe + 1),
                             indexing="ij")
        ring = np.ones(self.shape, dtype=bool)
        ring[1:-1, 1:-1] = False
        leaves = np.flatnonzero(ring & (gi >= 0) & (gi < nx) & (gj >= 0) & (gj < ny))
        gi, gj = gi.ravel()[leaves], gj.ravel()[leaves]
        px = np.searchsorted(starts[0], gi, side="right") - 1
        py = np.searchsorted(starts[1], gj, side="right") - 1
        # DMDA ranks run along x first; the owner's patch has row length its width + 2
        owner = px + py * len(widths[0])
        index = (gj - starts[1][py] + 1) * (widths[0][px] + 2) + (gi - starts[0][px] + 1)
        self.sf = PETSc.SF().create(comm=layout.getComm())
        self.sf.setGraph(int(np.prod(self.shape)), leaves.astype(PETSc.IntType),
                         np.stack([owner, index], axis=1).ravel().astype(PETSc.IntType))
        self.sf.setUp()

    def fill(self, patch):
        """The ring of ``patch`` (a flat float64 or float32 array) from its owners
        (collective)."""
        if self.sf is not None:
            parallel.broadcast_to_leaves(self.sf, patch)

    def load(self, owned, patch):
        """``patch`` = the owned values ``owned`` (flat, row-major), then its ring filled."""
        patch.reshape(self.shape)[1:-1, 1:-1] = owned.reshape(
            self.shape[0] - 2, self.shape[1] - 2)
        self.fill(patch)

    def destroy(self):
        if self.sf is not None:
            self.sf.destroy()


class StencilOperator:
    """y = A x from the stencil weights of an assembled symmetric Q1-pattern matrix A on the
    nodes of ``da`` (dof 1). ``read(A)`` takes the weights (again after A changes);
    ``mult(x, y)`` for global vectors of da's layout; ``as_matrix()`` the same as a PETSc
    (Python shell) matrix."""

    def __init__(self, da, use_compiled=True, share=None, regular_runs=True):
        self.da = da
        self.library = LIBRARY if use_compiled else None
        self.regular_runs = regular_runs
        self._owner = share is None
        if share is None:
            self.ghosted = ghosted_layout(da)
            self.ring = RingExchange(self.ghosted)
            self.x_patch = np.zeros(self.ring.shape).ravel()
        else:
            # another operator's ghosted layout and halo buffer (products run one at a time)
            self.ghosted, self.ring, self.x_patch = share.ghosted, share.ring, share.x_patch
        (xs, xe), (ys, ye) = da.getRanges()
        self.owned_shape = (ye - ys, xe - xs)
        self.ghost_shape = (ye - ys + 2, xe - xs + 2)
        self.diag = np.zeros(self.owned_shape)
        self.forward = np.zeros((len(FORWARD),) + self.ghost_shape)
        self.common = np.zeros(1 + len(FORWARD))      # diag, e, n, ne, nw of a regular node
        self.runs = np.zeros((self.owned_shape[0], 1 + 2 * RUNS_PER_ROW), dtype=np.intp)
        self._regular = np.zeros(self.owned_shape, dtype=bool)     # the nodes self.runs hold
        self._mat = None
        self._changed = None           # ghosted rows changed since take_changed_rows: all
        self._weight_args = None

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
        self.common[:] = self._most_common_weights()
        self._find_runs(0, self.owned_shape[0])
        self._changed = None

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
        # a weight of ghosted row g enters owned rows g - 1 (its node's) and g (north of it)
        touched = rows_j[here]
        if touched.size:
            self._find_runs(max(int(touched.min()) - 1, 0),
                            min(int(touched.max()) + 1, self.owned_shape[0]))
            if self._changed is not None:
                lo, hi = int(touched.min()), int(touched.max()) + 1
                was_lo, was_hi = self._changed
                self._changed = (lo, hi) if was_hi <= was_lo else \
                    (min(lo, was_lo), max(hi, was_hi))

    @property
    def changed_rows(self):
        """The ghosted rows [lo, hi) changed since the last take_changed_rows (None: all)."""
        return self._changed

    def take_changed_rows(self):
        """The ghosted rows [lo, hi) whose weights changed since the last call (None: all of
        them, a read came between), and from now on none: for the one reader that keeps
        copies of the weights (the fused V-cycle's smoother)."""
        changed, self._changed = self._changed, (0, 0)
        return changed

    # ---- the regular runs --------------------------------------------------------------

    def _nine_weights(self, rows):
        """The nine weights of the owned nodes of owned rows ``rows`` (a slice), in the
        order of the C loop: diag, e, e west, n, n south, ne, ne south-west, nw, nw
        south-east."""
        e, n, ne, nw = self.forward
        nx = self.owned_shape[1]
        here = slice(rows.start + 1, rows.stop + 1)
        south = slice(rows.start, rows.stop)
        centre, west, east = slice(1, nx + 1), slice(0, nx), slice(2, nx + 2)
        return (self.diag[rows], e[here, centre], e[here, west], n[here, centre],
                n[south, centre], ne[here, centre], ne[south, west], nw[here, centre],
                nw[south, east])

    def _most_common_weights(self):
        """(diag, e, n, ne, nw) most frequent among evenly spaced owned nodes."""
        e, n, ne, nw = (plane[1:-1, 1:-1] for plane in self.forward)
        nodes = np.stack([a.ravel() for a in (self.diag, e, n, ne, nw)], axis=1)
        sample = nodes[::max(1, len(nodes) // SAMPLE_NODES)]
        if not len(sample):
            return np.zeros(nodes.shape[1])
        values, counts = np.unique(sample, axis=0, return_counts=True)
        return values[np.argmax(counts)]

    def _find_runs(self, start, stop):
        """The regular runs of owned rows start..stop-1 (nothing regular unless
        ``regular_runs``)."""
        rows = slice(start, stop)
        if not self.regular_runs or stop <= start:
            self.runs[rows] = 0
            return
        d, e, n, ne, nw = self.common
        regular = np.ones((stop - start, self.owned_shape[1]), dtype=bool)
        for weights, value in zip(self._nine_weights(rows), (d, e, e, n, n, ne, ne, nw, nw)):
            regular &= weights == value
        if np.array_equal(regular, self._regular[rows]):
            return                      # the runs are a function of the mask alone
        self._regular[rows] = regular
        self.runs[rows] = 0
        edges = np.diff(np.pad(regular, ((0, 0), (1, 1))).astype(np.int8), axis=1)
        for j, row_edges in enumerate(edges, start):
            lo, hi = np.flatnonzero(row_edges == 1), np.flatnonzero(row_edges == -1)
            if len(lo) > RUNS_PER_ROW:
                longest = np.sort(np.argsort(hi - lo, kind="stable")[-RUNS_PER_ROW:])
                lo, hi = lo[longest], hi[longest]
            self.runs[j, 0] = len(lo)
            self.runs[j, 1:1 + 2 * len(lo)] = np.stack([lo, hi], axis=1).ravel()

    def regular_share(self):
        """The share of owned nodes in regular runs."""
        lo, hi = self.runs[:, 1::2], self.runs[:, 2::2]       # unused slots hold 0, 0
        return float(np.sum(hi - lo)) / max(1, self.diag.size)

    def weight_args(self):
        """The C loops' leading arguments: sizes, diag, the forward planes, c, runs, K (the
        arrays are changed in place only, so their addresses are taken once: numpy's
        ``ctypes`` attribute costs microseconds a call, and a V-cycle makes dozens)."""
        if self._weight_args is None:
            e, n, ne, nw = self.forward
            self._weight_args = (self.owned_shape[1], self.owned_shape[0],
                                 self.diag.ctypes.data, e.ctypes.data, n.ctypes.data,
                                 ne.ctypes.data, nw.ctypes.data, self.common.ctypes.data,
                                 self.runs.ctypes.data, RUNS_PER_ROW)
        return self._weight_args

    def _exchange(self, forward):
        """The forward weights over the ghosted patch: a neighbour's backward entries (the
        physical ring stays zero)."""
        self.forward[...] = 0.0
        for owned, plane in zip(forward, self.forward):
            self.ring.load(owned.ravel(), plane.reshape(-1))

    # ---- the product ---------------------------------------------------------------------

    def mult(self, x, y):
        """y = A x for global vectors (collective: one halo exchange of x)."""
        self.ring.load(x.getArray(readonly=True), self.x_patch)
        with y as ya:
            if self.library is not None:
                self.library.mg_apply(*self.weight_args(), self.x_patch.ctypes.data,
                                      ya.ctypes.data)
            else:
                ya[:] = self._apply_numpy(self.x_patch.reshape(self.ghost_shape)).ravel()

    def _apply_numpy(self, x):
        """The loop of mg_apply over whole arrays."""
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
            self.ring.destroy()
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
