"""Matrix-free Q1 coupling between pore pressure and displacement on the uniform grid.

The two products of the staggered step that involve the coupling matrix (Eq. 3.1.2),

    Qt du  (the volumetric term of the flow row)   and   Q p  (the pressure's force on the
    solid, momentum row),

are element loops: every element's block is alpha_e times one 4 x 8 matrix, so nothing per
element but alpha_e needs storing. An assembled Qt (FlowMatrices(assembled_coupling=True))
holds 18 nonzeros a row, 216 bytes a point, a large share of a coupled run's memory; this
operator holds a local vector of each DMDA (24 bytes a point) and reads the Biot
coefficients where FlowMatrices keeps them, so damage updates cost nothing here.

Element (i, j) joins nodes (i, j) .. (i+1, j+1) and belongs to the owner of node (i, j), so
every element is visited once; its other corners are ghost nodes of the owner (both DMDAs
have a stencil width >= 1). The mirror elements that straddle a symmetry or clamped side
(see FlowMatrices) take the coefficients of their inside neighbour; their corners beyond
the side read du as the mirror image (the side's signs) and pass no flow-row value, and the
force they put on those corners is folded back onto the images: exactly the folding of
the assembled matrix, so the two agree to round-off (tests/test_flow_assembly.py).

The loops run in plain C (q1_kernel.c, built by setup.py, loaded by pdflow.native; the flow
system's stencil loops are mg_kernel.c's, operator.py); without the library (``LIBRARY`` None,
``NATIVE.reason`` says why) the numpy version here runs, with the same results to round-off.
"""

import ctypes
import sysconfig
from pathlib import Path

import numpy as np
from petsc4py import PETSc

from pdflow import native

from . import q1

LIBRARY_PATH = Path(__file__).with_name("_q1_kernel" + sysconfig.get_config_var("EXT_SUFFIX"))
SOURCE_PATH = Path(__file__).with_name("q1_kernel.c")

# Element corners counter-clockwise from the lower-left node, as q1.NODES.
CORNER_I, CORNER_J = (0, 1, 1, 0), (0, 0, 1, 1)


class Box(ctypes.Structure):
    """q1_box of q1_kernel.c: the element range and the layout of the two local arrays."""
    _fields_ = [(name, ctypes.c_ssize_t) for name in (
        "ei0", "ej0", "nei", "nej", "nx", "ny",
        "p_gx", "p_gy", "p_stride", "u_gx", "u_gy", "u_stride")]


_ELEMENT_LOOP = (None, [ctypes.POINTER(Box)] + [ctypes.c_void_p] * 4)
SIGNATURES = {
    "q1_divergence": _ELEMENT_LOOP,
    "q1_pressure_force": _ELEMENT_LOOP,
}


def load(path=LIBRARY_PATH, source=SOURCE_PATH):
    """The Q1 loops at ``path`` as a native.NativeLibrary (the library, or why not)."""
    return native.load("compiled Q1 kernel", path, source, "q1", SIGNATURES)


NATIVE = load()
LIBRARY = NATIVE.library


def element_box(da_p, mirror):
    """(i0, i1), (j0, j1): lower-left nodes of this rank's elements, the owned ones and the
    mirror elements beyond its mirror sides (index -1 or n - 1)."""
    (xs, xe), (ys, ye) = da_p.getRanges()
    nx, ny = da_p.getSizes()
    i0 = -1 if xs == 0 and "left" in mirror else xs
    i1 = xe if xe == nx and "right" in mirror else min(xe, nx - 1)
    j0 = -1 if ys == 0 and "bottom" in mirror else ys
    j1 = ye if ye == ny and "top" in mirror else min(ye, ny - 1)
    return (i0, i1), (j0, j1)


class Q1Coupling:
    """Qt du and Q p without a matrix, on the DMDAs of p (dof 1) and u (dof 2).

    ``mirror`` maps a side to the (u_x, u_y) signs of the solid's mirror there, as for
    FlowMatrices; ``owned_elements`` is FlowMatrices.element_ranges. The coefficient arrays
    passed to the products have that shape (owned elements, indexed [j - j0, i - i0]).
    """

    def __init__(self, da_p, da_u, dx, mirror, owned_elements, use_compiled=True):
        self.da_p, self.da_u, self.mirror = da_p, da_u, dict(mirror)
        self.qt = np.ascontiguousarray(q1.coupling_matrix(dx).T)       # 4 x 8
        self.owned = owned_elements
        self.box_range = element_box(da_p, self.mirror)
        self.p_local = da_p.createLocalVec()
        self.u_local = da_u.createLocalVec()
        self.library = LIBRARY if use_compiled else None
        (i0, i1), (j0, j1) = self.box_range
        (pgx, pgy), (pmx, _) = self._ghost_corners(da_p)
        (ugx, ugy), (umx, _) = self._ghost_corners(da_u)
        nx, ny = da_p.getSizes()
        self.box = Box(i0, j0, i1 - i0, j1 - j0, nx, ny, pgx, pgy, pmx, ugx, ugy, umx)
        self.p_shape = tuple(reversed(self._ghost_corners(da_p)[1]))
        self.u_shape = tuple(reversed(self._ghost_corners(da_u)[1])) + (2,)
        # (ring, image, signs) of each mirror side this rank touches, x sides first, so that
        # a corner beyond both takes both signs (as FlowMatrices folds it)
        self.rings = [self._ring_slices(side) + (np.asarray(self.mirror[side]),)
                      for side in self._touched_mirror_sides()]
        self._alpha_cache = {}

    # ---- coefficients over the element box --------------------------------------------

    def extended(self, alpha):
        """alpha over the box: the owned elements' values with the mirror elements taking
        their inside neighbour's (C-contiguous, shape (nej, nei))."""
        (i0, i1), (j0, j1) = self.box_range
        (oi0, oi1), (oj0, oj1) = self.owned
        out = np.empty((j1 - j0, i1 - i0))
        a, b, c, d = oj0 - j0, oj1 - j0, oi0 - i0, oi1 - i0
        out[a:b, c:d] = alpha                  # np.pad(mode="edge"), without its overhead
        out[:a, c:d], out[b:, c:d] = out[a, c:d], out[b - 1, c:d]
        out[:, :c], out[:, d:] = out[:, c:c + 1], out[:, d - 1:d]
        return out

    def _alpha(self, alpha, key):
        """The extended array of ``alpha``, kept under ``key`` (a name and a revision) so
        that a step pays for it only when the coefficients change."""
        cached = self._alpha_cache.get(key[0])
        if cached is None or cached[0] != key[1]:
            cached = (key[1], self.extended(alpha))
            self._alpha_cache[key[0]] = cached
        return cached[1]

    # ---- mirror rings --------------------------------------------------------------------

    def _ring_slices(self, side):
        """(ring, image) index tuples of the node layer beyond a mirror side and the layer
        it mirrors, in a ghosted local [j, i, c] array of da_u."""
        (ugx, ugy), _ = self._ghost_corners(self.da_u)
        nx, ny = self.da_p.getSizes()
        every = slice(None)
        if side in ("left", "right"):
            beyond, image = (-1, 0) if side == "left" else (nx, nx - 1)
            return (every, beyond - ugx), (every, image - ugx)
        beyond, image = (-1, 0) if side == "bottom" else (ny, ny - 1)
        return (beyond - ugy, every), (image - ugy, every)

    def _touched_mirror_sides(self):
        (xs, xe), (ys, ye) = self.da_p.getRanges()
        nx, ny = self.da_p.getSizes()
        touches = {"left": xs == 0, "right": xe == nx, "bottom": ys == 0, "top": ye == ny}
        return [side for side in ("left", "right", "bottom", "top")
                if side in self.mirror and touches[side]]

    def _fill_mirror_rings(self, u):
        """du beyond each mirror side = the side's signs times its image."""
        for ring, image, signs in self.rings:
            u[ring] = u[image] * signs

    def _fold_mirror_rings(self, f):
        """The adjoint of the fill: force beyond each mirror side added, with the signs, onto
        the image, and cleared."""
        for ring, image, signs in self.rings:
            f[image] += f[ring] * signs
            f[ring] = 0.0

    # ---- the two products ----------------------------------------------------------------

    def divergence(self, du, alpha, out, key):
        """out = Qt du for the global u-vector du; alpha over the owned elements, ``key`` (a
        name and a revision) names it for the cache. Collective."""
        alpha_box = self._alpha(alpha, key)
        self.da_u.globalToLocal(du, self.u_local)
        self.p_local.set(0.0)
        with self.u_local as u_flat, self.p_local as p_flat:
            u, p = u_flat.reshape(self.u_shape), p_flat.reshape(self.p_shape)
            self._fill_mirror_rings(u)
            if self.library is not None:
                self.library.q1_divergence(ctypes.byref(self.box), self.qt.ctypes.data,
                                           alpha_box.ctypes.data, u.ctypes.data,
                                           p.ctypes.data)
            else:
                self._divergence_numpy(alpha_box, u, p)
        out.set(0.0)
        self.da_p.localToGlobal(self.p_local, out, addv=PETSc.InsertMode.ADD_VALUES)
        return out

    def pressure_force(self, p_global, alpha, out, key):
        """out = Q p (a global u-vector) for the global p-vector p_global. Collective."""
        alpha_box = self._alpha(alpha, key)
        self.da_p.globalToLocal(p_global, self.p_local)
        self.u_local.set(0.0)
        with self.p_local as p_flat, self.u_local as f_flat:
            p, f = p_flat.reshape(self.p_shape), f_flat.reshape(self.u_shape)
            if self.library is not None:
                self.library.q1_pressure_force(ctypes.byref(self.box), self.qt.ctypes.data,
                                               alpha_box.ctypes.data, p.ctypes.data,
                                               f.ctypes.data)
            else:
                self._pressure_force_numpy(alpha_box, p, f)
            self._fold_mirror_rings(f)
        out.set(0.0)
        self.da_u.localToGlobal(self.u_local, out, addv=PETSc.InsertMode.ADD_VALUES)
        return out

    # ---- numpy versions of the C loops ---------------------------------------------------

    def _padded_p(self):
        """A zero array over every corner of the box's elements, [j, i] with origin
        (i0, j0), and the slices of it that the ghosted p array covers."""
        (i0, i1), (j0, j1) = self.box_range
        (gx, gy), (mx, my) = self._ghost_corners(self.da_p)
        nx, ny = self.da_p.getSizes()
        lo_i, hi_i = max(i0, gx), min(i1 + 1, gx + mx, nx)
        lo_j, hi_j = max(j0, gy), min(j1 + 1, gy + my, ny)
        padded = np.zeros((j1 - j0 + 1, i1 - i0 + 1))
        in_padded = (slice(lo_j - j0, hi_j - j0), slice(lo_i - i0, hi_i - i0))
        in_p = (slice(lo_j - gy, hi_j - gy), slice(lo_i - gx, hi_i - gx))
        return padded, in_padded, in_p

    def _corners(self, array, origin):
        """Views of corner k = 0..3 of every box element in an array with ``origin``."""
        (i0, i1), (j0, j1) = self.box_range
        gx, gy = origin
        return [array[j0 + dj - gy:j1 + dj - gy, i0 + di - gx:i1 + di - gx]
                for di, dj in zip(CORNER_I, CORNER_J)]

    def _divergence_numpy(self, alpha_box, u, p):
        (i0, _), (j0, _) = self.box_range
        ue = self._corners(u, self._ghost_corners(self.da_u)[0])
        out, in_out, in_p = self._padded_p()
        targets = self._corners(out, (i0, j0))
        for k in range(4):
            targets[k] += alpha_box * sum(self.qt[k, 2 * m + c] * ue[m][..., c]
                                          for m in range(4) for c in (0, 1))
        p[in_p] += out[in_out]     # corners beyond the node grid are dropped

    def _pressure_force_numpy(self, alpha_box, p, f):
        (i0, _), (j0, _) = self.box_range
        padded, in_padded, in_p = self._padded_p()
        padded[in_padded] = p[in_p]      # p = 0 beyond the node grid
        pe = self._corners(padded, (i0, j0))
        targets = self._corners(f, self._ghost_corners(self.da_u)[0])
        for m in range(4):
            for c in (0, 1):
                targets[m][..., c] += alpha_box * sum(self.qt[k, 2 * m + c] * pe[k]
                                                      for k in range(4))

    @staticmethod
    def _ghost_corners(da):
        """((gx, gy), (mx, my)): origin and extent of da's ghosted local arrays."""
        start, extent = da.getGhostCorners()
        return tuple(start[:2]), tuple(extent[:2])

    def destroy(self):
        self.p_local.destroy()
        self.u_local.destroy()
