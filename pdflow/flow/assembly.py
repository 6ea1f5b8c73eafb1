"""Global flow matrices S, H and Q^T on the flow DMDA, and the flow loads.

The flow nodes are the material points at the cell centres of the regular grid: node (i, j)
sits at (x0 + (i + 1/2) dx, y0 + (j + 1/2) dx).  Q1 element (i, j) joins the nodes (i, j),
(i+1, j), (i+1, j+1), (i, j+1) and belongs to the rank that owns node (i, j), so every
element is assembled exactly once and its other nodes lie in that rank's ghost layer (BOX
stencil, width >= 1).  Per-element coefficients are numpy arrays of shape
``FlowMatrices.element_shape`` indexed [j - j0, i - i0] for the owned elements (i, j), as
every pdflow array (row y, column x; x fastest in memory, PETSc's order).

Matrices (Eqs. 3.1.1-3.1.4; Q^T of Eq. 3.1.2):
  S  = sum_e s_e integral N_p^T N_p,               rows and columns on da_p
  H  = sum_e (k_e/mu_w) integral grad N_p^T grad N_p, rows and columns on da_p
  Qt = sum_e alpha_e (integral (L N_u)^T m N_p)^T,   rows on da_p, columns on da_u
The nonzero pattern is that of the Q1 stencil, preallocated exactly and frozen after the
first assembly, so that coefficient changes are pure value updates.
"""

from dataclasses import dataclass

import numpy as np
from petsc4py import PETSc

from pdflow import parallel

from . import q1
from .nonzero import NonzeroParts
from .stencil import Q1Coupling

# Element corners, counter-clockwise from the lower-left node: the order of q1.NODES.
CORNERS = np.array([[0, 0], [1, 0], [1, 1], [0, 1]])

SIDES = ("left", "right", "bottom", "top")


def owned_element_ranges(da):
    """((i0, i1), (j0, j1)): the elements whose lower-left node this rank owns."""
    (xs, xe), (ys, ye) = da.getRanges()
    nx, ny = da.getSizes()
    return (xs, min(xe, nx - 1)), (ys, min(ye, ny - 1))


def global_indices(da, i, j, component=0):
    """PETSc global indices of grid nodes (i, j) in this rank's ghosted patch."""
    (gxs, gxe), (gys, _) = da.getGhostRanges()
    dof = da.getDof()
    local = ((np.asarray(i) - gxs) + (np.asarray(j) - gys) * (gxe - gxs)) * dof + component
    return da.getLGMap().apply(local.astype(PETSc.IntType).ravel()).reshape(local.shape)


def owned_nodes(da):
    """Grid indices (I, J) of the owned nodes, arrays indexed [j - ys, i - xs]."""
    (xs, xe), (ys, ye) = da.getRanges()
    return np.meshgrid(np.arange(xs, xe), np.arange(ys, ye))


def _side(da, side):
    """(axis normal to the side, grid index of the side's nodes along that axis)."""
    if side not in SIDES:
        raise ValueError(f"side must be one of {SIDES}, not {side!r}")
    nx, ny = da.getSizes()
    return {"left": (0, 0), "right": (0, nx - 1), "bottom": (1, 0), "top": (1, ny - 1)}[side]


def side_nodes(da, side):
    """Global indices of the owned nodes on one side of the node grid."""
    axis, index = _side(da, side)
    nodes = owned_nodes(da)
    on_side = nodes[axis] == index
    return global_indices(da, nodes[0][on_side], nodes[1][on_side])


def _q1_preallocation(da):
    """Diagonal- and off-diagonal-block nonzeros per owned row of a Q1 matrix: a node
    couples to each of its (up to) nine neighbours in the 3 x 3 box around it."""
    (xs, xe), (ys, ye) = da.getRanges()
    nx, ny = da.getSizes()
    i, j = owned_nodes(da)
    d_nnz = np.zeros(i.shape, dtype=PETSc.IntType)
    o_nnz = np.zeros(i.shape, dtype=PETSc.IntType)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            ii, jj = i + di, j + dj
            inside = (ii >= 0) & (ii < nx) & (jj >= 0) & (jj < ny)
            owned = (ii >= xs) & (ii < xe) & (jj >= ys) & (jj < ye)
            d_nnz += owned
            o_nnz += inside & ~owned
    # [j, i] arrays ravel with x fastest, as PETSc numbers a rank's nodes.
    return d_nnz.ravel(), o_nnz.ravel()


def _q1_matrix(da_p, column_dof):
    """AIJ matrix, rows on the nodes of da_p, ``column_dof`` columns per node (1 for p,
    2 for u: the two DMDAs share ownership ranges, so the column layout is that of da_u's
    global vectors), with the Q1 pattern preallocated exactly."""
    d_nnz, o_nnz = _q1_preallocation(da_p)
    n_local, (nx, ny) = d_nnz.size, da_p.getSizes()
    mat = PETSc.Mat().createAIJ(
        size=((n_local, nx * ny), (column_dof * n_local, column_dof * nx * ny)),
        nnz=(column_dof * d_nnz, column_dof * o_nnz),
        comm=da_p.getComm(),
    )
    mat.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, True)
    return mat


@dataclass(frozen=True)
class ElementChange:
    """What an update changed: at ``revision``, the owned and mirror ``elements`` (indices
    of FlowMatrices' element list) and their coefficients' changes ``storage`` and
    ``mobility`` (zeros if that coefficient was kept), one a changed element."""
    revision: int
    elements: np.ndarray
    storage: np.ndarray
    mobility: np.ndarray


class FlowMatrices:
    """S, H and Qt = Q^T of Eq. (3.1.1), assembled from per-element coefficients.

    storage   s_e         [1/Pa]            S  = sum_e s_e int N_p^T N_p            (3.1.4)
                                            (``lumped_storage``: its row sums, diagonal)
    mobility  k_e / mu_w  [m^2/(Pa s)]      H  = sum_e (k_e/mu_w) int grad N_p^T grad N_p (3.1.3)
    biot      alpha_e     [-]               Qt = sum_e alpha_e (int (L N_u)^T m N_p)^T (3.1.2)

    Each coefficient is a scalar or an array of ``element_shape`` over the owned elements.

    ``mirror`` maps a side to the (u_x, u_y) signs of the solid's mirror there (symmetry:
    normal component odd; clamped: both odd). The elements spanning node to node stop half
    a cell short of such a side; with a mirror the element between the boundary nodes and
    their images is added, its beyond-the-side corners folded onto the images (p even, u
    with the signs): the discretisation of the mirror-extended body, of which the real one
    is half. Without it the coupling Q p would carry a spurious boundary force alpha p on
    the nodes next to a symmetry plane, and the flow would miss the half cell there.

    Coefficient changes (damage turning reservoir into transition or fracture elements,
    Eqs. 2.2.6-2.2.8) go through ``update``: for the changed elements only, (new - old) K_e
    is added into the frozen pattern (ADD_VALUES, no new nonzeros, no mallocs), and the
    stored coefficients are replaced.  Rounding drift after many updates is of order
    (number of updates) x eps x |K_e|; ``assemble`` rebuilds everything from the stored
    coefficients.  ``revision`` increases whenever the matrices change, so that a solver
    knows to rebuild its system matrix.
    """

    def __init__(self, da_p, da_u, dx, storage, mobility, biot, mirror=None,
                 momentum_biot=None, assembled_coupling=False, lumped_storage=False):
        if da_p.getSizes() != da_u.getSizes() or da_p.getRanges() != da_u.getRanges():
            raise ValueError("da_p and da_u need the same sizes and ownership ranges")
        self.da_p, self.da_u, self.dx = da_p, da_u, float(dx)
        self.mirror = dict(mirror or {})
        self.element_ranges = owned_element_ranges(da_p)
        (i0, i1), (j0, j1) = self.element_ranges
        self.element_shape = (j1 - j0, i1 - i0)
        self.S = _q1_matrix(da_p, 1)
        self.H = _q1_matrix(da_p, 1)
        self._cols_p, self._mirror_rows, self._mirror_u_signs, self._source = \
            self._element_dofs()
        self._n_owned = self._source.size - len(self._mirror_rows)
        # coefficient name -> (matrix, element matrix, columns are u dofs)
        self._terms = {
            "storage": (self.S, (q1.lumped_storage_matrix if lumped_storage
                                 else q1.storage_matrix)(self.dx), False),
            "mobility": (self.H, q1.permeability_matrix(self.dx), False),
        }
        self.storage = self._coefficient(storage)
        self.mobility = self._coefficient(mobility)
        self.biot = self._coefficient(biot)
        self.momentum_biot = None if momentum_biot is None else self._coefficient(momentum_biot)
        # The coupling: matrix-free by default (stencil.py); assembled on request, as the
        # reference the tests hold the stencil to.
        self.Qt = self.Qm = self.coupling = None
        if assembled_coupling:
            self.Qt = _q1_matrix(da_p, 2)
            self._terms["biot"] = (self.Qt, q1.coupling_matrix(self.dx).T, True)
            if momentum_biot is not None:
                self.Qm = _q1_matrix(da_p, 2)
                self._terms["momentum_biot"] = (self.Qm, q1.coupling_matrix(self.dx).T, True)
        else:
            self.coupling = Q1Coupling(da_p, da_u, self.dx, self.mirror, self.element_ranges)
        self.revision = 0
        self.coupling_revision = 0   # the assembled coupling: up when a Biot coefficient changes
        self._nonzero = NonzeroParts()
        self.change = None           # the last update (``ElementChange``)
        self._work = None            # a vector on da_p for the content form's products
        self.assemble()
        for mat, *_ in self._terms.values():
            # From now on a coefficient change may only change values.
            mat.setOption(PETSc.Mat.Option.NEW_NONZERO_LOCATION_ERR, True)

    def element_grid(self):
        """Grid indices (I, J) of the owned elements, arrays of ``element_shape``; the
        centre of element (i, j) is at (x0 + (i + 1) dx, y0 + (j + 1) dx)."""
        (i0, i1), (j0, j1) = self.element_ranges
        return np.meshgrid(np.arange(i0, i1), np.arange(j0, j1))

    def mirror_element_grid(self):
        """Elements straddling this rank's mirror sides: (I, J) of their lower-left corners
        (one index -1 or n - 1, i.e. a corner beyond the side), flat."""
        (xs, xe), (ys, ye) = self.da_p.getRanges()
        nx, ny = self.da_p.getSizes()
        lo_i = -1 if xs == 0 and "left" in self.mirror else xs
        hi_i = xe if xe == nx and "right" in self.mirror else min(xe, nx - 1)
        lo_j = -1 if ys == 0 and "bottom" in self.mirror else ys
        hi_j = ye if ye == ny and "top" in self.mirror else min(ye, ny - 1)
        i, j = (a.ravel() for a in np.meshgrid(np.arange(lo_i, hi_i), np.arange(lo_j, hi_j)))
        outside = (i < 0) | (i >= nx - 1) | (j < 0) | (j >= ny - 1)
        return i[outside], j[outside]

    def _fold(self, ci, cj):
        """Corner nodes beyond a mirror side onto their images: (node i, node j, sign of
        u_x, sign of u_y)."""
        nx, ny = self.da_p.getSizes()
        sx, sy = np.ones(ci.shape), np.ones(ci.shape)
        folded = [ci, cj]
        for axis, (low, high, n) in enumerate((("left", "right", nx), ("bottom", "top", ny))):
            c = folded[axis]
            for side, beyond, image in ((low, c < 0, -1 - c), (high, c > n - 1, 2 * n - 1 - c)):
                if side in self.mirror:
                    sx = np.where(beyond, sx * self.mirror[side][0], sx)
                    sy = np.where(beyond, sy * self.mirror[side][1], sy)
                    folded[axis] = np.where(beyond, image, folded[axis])
        return folded[0], folded[1], sx, sy

    def _element_dofs(self):
        """For the owned elements followed by the mirror elements: the global p indices of
        their corners (n x 4, corners beyond a mirror side folded onto their images); for the
        mirror elements only, their rows (-1 for a corner beyond the side, which PETSc skips)
        and the sign of each u column (m x 8, ordered ux0, uy0, ux1, uy1, ...); and each
        element's source: the owned element whose coefficients it takes (itself, or the
        neighbour across the mirror side).  The u columns are 2 p + component (the two DMDAs
        share ownership ranges, so da_u numbers node k's dofs 2 k and 2 k + 1); owned
        elements have all rows and unit signs.  Nothing per element is stored that these
        rules give, so the persistent index data is 16 bytes per element (a Q1 element's
        4 x 8 Qt block alone would take 256)."""
        i, j = (a.ravel() for a in self.element_grid())
        mi, mj = self.mirror_element_grid()
        nx, ny = self.da_p.getSizes()
        (i0, i1), (j0, j1) = self.element_ranges
        si, sj = np.clip(mi, 0, nx - 2), np.clip(mj, 0, ny - 2)
        if np.any((si < i0) | (si >= i1) | (sj < j0) | (sj >= j1)):
            raise ValueError("a rank beside a mirror side must own at least two node rows")
        source = np.concatenate([np.arange(i.size), (sj - j0) * (i1 - i0) + (si - i0)])
        ci = np.concatenate([i, mi]).reshape(-1, 1) + CORNERS[:, 0]
        cj = np.concatenate([j, mj]).reshape(-1, 1) + CORNERS[:, 1]
        fi, fj, sx, sy = self._fold(ci[i.size:], cj[i.size:])
        inside = (ci[i.size:] >= 0) & (ci[i.size:] < nx) & (cj[i.size:] >= 0) & \
            (cj[i.size:] < ny)
        cols_p = np.concatenate([global_indices(self.da_p, i.reshape(-1, 1) + CORNERS[:, 0],
                                                j.reshape(-1, 1) + CORNERS[:, 1]),
                                 global_indices(self.da_p, fi, fj)]).reshape(-1, 4)
        mirror_rows = np.where(inside, cols_p[i.size:], -1)
        u_signs = np.stack([sx, sy], axis=-1).reshape(-1, 8)
        return cols_p, mirror_rows, u_signs, source.astype(PETSc.IntType)

    def _element_block(self, name, elements):
        """Rows, columns and per-entry signs (None: all +1) of the selected elements (an
        index array, increasing) for one term."""
        _, _, u_columns = self._terms[name]
        cols_p = self._cols_p[elements]
        mirror = elements >= self._n_owned
        rows = cols_p.copy()
        signs = None
        if mirror.any():
            rows[mirror] = self._mirror_rows[elements[mirror] - self._n_owned]
        if u_columns:
            cols = (2 * cols_p[:, :, None] + np.arange(2, dtype=cols_p.dtype)).reshape(-1, 8)
            if mirror.any():
                signs = np.ones((elements.size, 8))
                signs[mirror] = self._mirror_u_signs[elements[mirror] - self._n_owned]
                signs = signs[:, None, :]
            return rows, cols, signs
        return rows, cols_p, None

    def _coefficient(self, value):
        return np.array(np.broadcast_to(np.asarray(value, dtype=float), self.element_shape))

    #: elements per setValuesRCV call: bounds the transient value arrays (32 doubles an
    #: element for Qt) to a few MB whatever the grid.
    CHUNK = 1 << 15

    def _add(self, name, elements, factors):
        """ADD factor_e * K_e of the selected elements (an increasing index array over owned
        and mirror elements, with one factor each) to a matrix, in chunks."""
        mat, k_e, _ = self._terms[name]
        for start in range(0, elements.size, self.CHUNK):
            chunk = slice(start, start + self.CHUNK)
            rows, cols, signs = self._element_block(name, elements[chunk])
            values = factors[chunk, None, None] * k_e[None]
            if signs is not None:
                values *= signs
            mat.setValuesRCV(rows, cols, values.reshape(len(values), -1),
                             addv=PETSc.InsertMode.ADD_VALUES)

    def assemble(self):
        """Build S, H and Qt from scratch out of the stored coefficients (collective)."""
        if self.S is None:
            raise RuntimeError("the storage matrix was released: the coefficients are frozen")
        every = np.arange(self._source.size)
        for name, (mat, *_) in self._terms.items():
            mat.zeroEntries()
            self._add(name, every, getattr(self, name).ravel()[self._source])
            mat.assemble()
        self.overwritten()

    def overwritten(self):
        """The matrices' values changed wholesale (an assembly, a checkpoint read into them)."""
        self.revision += 1
        self.coupling_revision += 1

    def coupling_nonzero(self, momentum=False):
        """The assembled Qt (Qm with ``momentum``) without its stored zeros (``NonzeroParts``):
        its products are the assembled matrix's to rounding (the zeros only regroup PETSc's
        sums), over the elements that couple only. Collective."""
        name = "Qm" if momentum else "Qt"
        return self._nonzero.of(name, getattr(self, name), self.coupling_revision)

    def divergence(self, du, out):
        """out = Qt du: the flow row's volumetric term of a displacement increment (a global
        vector of da_u). Collective."""
        if self.coupling is None:
            self.coupling_nonzero().mult(du, out)
            return out
        return self.coupling.divergence(du, self.biot, out, key=("biot", self.revision))

    def pressure_force(self, p, out):
        """out = Q p (a global vector of da_u): the pressure's nodal force on the solid, with
        the momentum row's own Biot coefficients where it has them (fracture elements).
        Collective."""
        momentum = self.momentum_biot is not None
        if self.coupling is None:
            self.coupling_nonzero(momentum).multTranspose(p, out)
            return out
        name = "momentum_biot" if momentum else "biot"
        return self.coupling.pressure_force(p, getattr(self, name), out,
                                            key=(name, self.revision))

    def matrices(self):
        """{name: matrix} of the assembled matrices (a checkpoint holds them)."""
        names = {"S": self.S, "H": self.H, "Qt": self.Qt, "Qm": self.Qm}
        return {name: mat for name, mat in names.items() if mat is not None}

    def update(self, changed, storage=None, mobility=None, biot=None, momentum_biot=None,
               content=None):
        """Change the coefficients of the elements marked in ``changed`` (a boolean array
        of ``element_shape``) to the given arrays' values there (None: keep), by adding
        (new - old) K_e of those elements (and of the mirror elements that copy them) only.
        ``content`` = (p, u, stored, skeleton), for the content form of the flow row: the
        vectors ``stored`` and ``skeleton`` (on da_p) are overwritten with the change the
        update makes to each node's fluid content S p + Qt u, (S_new - S_old) p and
        (Qt_new - Qt_old) u (left as they are when nothing changed).
        Collective; returns the number of changed elements over all ranks (0: nothing was
        done)."""
        if self.S is None:
            raise RuntimeError("the storage matrix was released: the coefficients are frozen")
        changed = np.asarray(changed, dtype=bool)
        if changed.shape != self.element_shape:
            raise ValueError(f"changed has shape {changed.shape}, not {self.element_shape}")
        n_changed = parallel.total(self.da_p.getComm().tompi4py(), int(changed.sum()))
        if n_changed == 0:
            return 0
        if content is not None:
            p, u, stored, skeleton = content
            self.S.mult(p, stored)                               # S_old p
            old_biot = self.biot.copy()
            if self.coupling is None:
                self.coupling_nonzero().mult(u, skeleton)
        touched = np.flatnonzero(changed.ravel()[self._source])
        sources = self._source[touched]
        differences = {}
        for name, value in (("storage", storage), ("mobility", mobility), ("biot", biot),
                            ("momentum_biot", momentum_biot)):
            if value is None:
                continue
            old, new = getattr(self, name), self._coefficient(value)
            if name in self._terms:
                differences[name] = new.ravel()[sources] - old.ravel()[sources]
                self._add(name, touched, differences[name])
            old[changed] = new[changed]
        # Every rank assembles every matrix: assembly is collective, and a rank's changed
        # elements add to rows that other ranks own.
        for mat, *_ in self._terms.values():
            mat.assemble()
        self.revision += 1
        if self.coupling is None:
            coupled = any(np.any(differences.get(n, 0.0) != 0.0) for n in ("biot", "momentum_biot"))
            if parallel.anywhere(self.da_p.getComm().tompi4py(), bool(coupled)):
                self.coupling_revision += 1
        zero = np.zeros(touched.size)
        self.change = ElementChange(self.revision, touched, differences.get("storage", zero),
                                    differences.get("mobility", zero))
        if content is not None:
            self._content_change(p, u, stored, skeleton, old_biot)
        return n_changed

    def change_blocks(self, mobility_weight):
        """The last update's change of S + mobility_weight H element by element: (PETSc rows,
        -1 for a mirror element's corners beyond its side; PETSc columns; values (m, 4, 4),
        [a, b] the entry of corner a's row and corner b's column)."""
        change = self.change
        rows, cols, _ = self._element_block("storage", change.elements)
        (_, storage, _), (_, mobility, _) = self._terms["storage"], self._terms["mobility"]
        values = change.storage[:, None, None] * storage[None] + \
            (mobility_weight * change.mobility)[:, None, None] * mobility[None]
        return rows, cols, values

    def _content_change(self, p, u, stored, skeleton, old_biot):
        """stored = S_new p - (S_old p, which it holds); skeleton the same for Qt u: the
        differences of separate products, exactly zero in the rows no change touched."""
        if self._work is None:
            self._work = self.S.createVecLeft()
        self.S.mult(p, self._work)
        stored.aypx(-1.0, self._work)
        if self.coupling is None:
            self.coupling_nonzero().mult(u, self._work)
            skeleton.aypx(-1.0, self._work)
        else:
            # the coupling is linear in alpha: unchanged elements add exact zeros
            self.coupling.divergence(u, self.biot - old_biot, skeleton,
                                     key=("biot change", self.revision))

    def release_storage(self):
        """Free S once the solver has built its system from it, for flow whose coefficients
        never change: the step itself needs only the system matrix, H and the coupling's
        Biot coefficients (ThetaStep).
        ``update`` and ``assemble`` are refused from then on."""
        self.S.destroy()
        self.S = None
        del self._terms["storage"]
        # what only assembly and updates read (about 40 bytes an element)
        self._cols_p = self._mirror_rows = self._mirror_u_signs = self._source = None
        self.storage = self.mobility = None

    def release_mobility(self):
        """Free H as well, once the solver holds its product in another form (ThetaStep(frozen=True):
        the stencil weights, 40 bytes a point instead of 112). Only after release_storage."""
        if self.S is not None:
            raise RuntimeError("release_mobility comes after release_storage")
        self.H.destroy()
        self.H = None
        del self._terms["mobility"]

    def destroy(self):
        self._nonzero.destroy({"Qt": self.Qt, "Qm": self.Qm})
        for mat, *_ in self._terms.values():
            mat.destroy()
        if self._work is not None:
            self._work.destroy()
        if self.coupling is not None:
            self.coupling.destroy()

