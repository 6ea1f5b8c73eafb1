"""Solid boundary conditions applied non-locally: the outer ghost frame of each local array,
a layer of width g (the family's reach, delta rounded down to points) outside the body, is
filled by the side's rule.

- ``free``: the frame holds no material (V = 0): the bonds that would cross the side are
  absent and the surface is traction free (with the usual PD surface effect).
- ``symmetry``: the frame mirrors the body about the side, normal displacement odd and
  tangential even, scalars (dilatation, weighted volume, pressure) even. It is a roller (no
  normal motion, no shear traction) and, being an exact mirror, has no surface effect; a
  symmetry plane of a half model and the sides of a 1D column or strip are exact uses.
- ``clamped``: the standard PD fictitious fixed layer. The frame points are material
  (V = dx^2) held at u = 0 (and v = 0), and their dilatation theta_j and weighted volume m_j
  are their own, over their families truncated at the frame's outer edge, with the body's
  quadrature factors and bond flags (pdflow.peridynamics.layer, called by the solid after
  the dilatation pass). The force on the body is then minus the gradient of the energy of
  body + layer, so the stiffness on the free DOFs is symmetric, cracked or not. (An earlier
  version mirrored the body with both components odd and theta, m even: an odd mirror whose
  frame copies an interior theta is the energy of no body; its stiffness was non-symmetric
  and, once cracked, had complex eigenvalues: energy growth at any dt.)

  Other scalars at a clamped side keep the even mirror of ``fill_scalar_frame``: the point
  volumes (V = dx^2) and the pore pressure of the PD coupling term. The pressure is a given
  field in the solid's step (it is not a function of u), so its frame value does not enter
  the stiffness; mirrored even it matches the flow's mirror elements (p folded even) and a
  uniform p exerts no force on the points beside the side, as in the continuum where u is
  prescribed on the side; p = 0 in the frame would put a spurious alpha p / delta force on
  them (and with drained sides, as in the forerunning scenes, p is about 0 there anyway).

Mirror image of point index i across the low side is -1 - i, across the high side 2 n - 1 - i
(the side lies half a spacing beyond the outermost points). Only ranks touching a side fill
it; a rank's owned width is at least the ghost width, so the mirrored points are its own.
"""

import numpy as np

#: sign of each displacement component in the mirror, per kind, for a side normal to x.
#: The solid's frame at a clamped side is the fixed layer (u = 0, ``FIXED``) and does not use
#: its entry; the flow's mirror elements do (pdflow.flow.problem.mirror_signs), and for them
#: a clamped side stays the odd fold (-1, -1), deliberately not u = 0 beyond (0, 0):
#: - the Q1 element straddling the side stands for the continuum condition u = 0 on the
#:   side line, half a cell beyond the boundary nodes: the odd ghost gives it (u = 0 midway),
#:   u = 0 at the layer nodes a cell away would leave u_0 / 2 on the side;
#: - the mirror elements count the image half of p (even) only through the u columns folded
#:   with the mirror's signs (the flow has rows for the real nodes only). With the odd fold a
#:   uniform p pushes on no node, as in the continuum with u prescribed on the side; with
#:   (0, 0) it pushes every node beside the side towards it by alpha p dx / 2
#:   (tests/test_clamped_layer.py), a spurious load on the free points there.
#: Either way the momentum row uses the transpose of the flow row's Qt, so the coupled
#: operator stays symmetric; the choice is one of accuracy.
NORMAL_X_SIGNS = {"symmetry": (-1.0, 1.0), "clamped": (-1.0, -1.0)}
NORMAL_Y_SIGNS = {"symmetry": (1.0, -1.0), "clamped": (-1.0, -1.0)}
#: kinds whose vector (displacement, velocity) frame is the fixed layer, held at zero
FIXED = ("clamped",)


def side_slices(side, g, n_local):
    """(ghost slice, mirrored-source slice) along the axis normal to ``side``."""
    if side in ("left", "bottom"):
        return slice(0, g), slice(2 * g - 1, g - 1, -1)
    return slice(g + n_local, 2 * g + n_local), slice(g + n_local - 1, n_local - 1, -1)


def fill_frame(array, grid, kinds, signs_x=None, signs_y=None):
    """Fill the outer ghost frame of a local array in place.

    ``signs_x``/``signs_y`` map a boundary kind to per-component mirror signs for vector
    arrays; None mirrors a scalar even. Free sides get zero. The x sides are filled first on
    every row that holds body data (owned rows and the ghost rows of neighbouring ranks,
    whose outer-x points no neighbour provides), then the y sides over the whole width, so
    the corners compose both rules.
    """
    g = grid.ghost
    first = g if grid.touches["bottom"] else 0
    last = g + grid.ny_local if grid.touches["top"] else grid.ny_local + 2 * g
    rows = slice(first, last)
    for side in ("left", "right"):
        if grid.touches[side]:
            ghost, source = side_slices(side, g, grid.nx_local)
            mirror(array, (rows, ghost), (rows, source), kinds[side], signs_x)
    for side in ("bottom", "top"):
        if grid.touches[side]:
            ghost, source = side_slices(side, g, grid.ny_local)
            every = slice(None)
            mirror(array, (ghost, every), (source, every), kinds[side], signs_y)


def mirror(array, ghost, source, kind, signs):
    if kind == "free" or (signs is not None and kind in FIXED):
        array[ghost] = 0.0
    elif signs is None:
        array[ghost] = array[source]
    else:
        array[ghost] = array[source] * np.asarray(signs[kind])


def fill_vector_frame(array, grid, kinds):
    """Displacement or velocity: mirror signs by side orientation and kind; zero in the
    fixed layer of a clamped side."""
    fill_frame(array, grid, kinds, NORMAL_X_SIGNS, NORMAL_Y_SIGNS)


def fill_scalar_frame(array, grid, kinds):
    """Dilatation, pressure, weighted volume: even mirror (free sides zero). At a clamped
    side the solid then overwrites dilatation and 1/m with the fixed layer's own."""
    fill_frame(array, grid, kinds)


def point_volumes(grid, kinds):
    """V_j over the local array: dx^2 for material (body, mirrored frame or fixed layer), 0
    where absent (free sides, and the corners beside them)."""
    vol = np.full(grid.local_shape, grid.dx * grid.dx)
    fill_scalar_frame(vol, grid, kinds)
    return vol
