"""Solid boundary conditions applied non-locally: the outer ghost frame of each local array,
a layer of width delta outside the body, is filled by the side's rule.

- ``free``: the frame holds no material (V = 0): the bonds that would cross the side are
  absent and the surface is traction free (with the usual PD surface effect).
- ``symmetry``: the frame mirrors the body about the side, normal displacement odd and
  tangential even. It is a roller (no normal motion, no shear traction) and, being an exact
  mirror, has no surface effect; a symmetry plane of a half model and the sides of a 1D
  column or strip are exact uses.
- ``clamped``: the frame mirrors the body with both displacement components odd, so the
  displacement vanishes on the side. Scalars (dilatation, pressure) are mirrored even, which
  is exact for ``symmetry`` and an approximation of the fictitious layer for ``clamped``.

Mirror image of point index i across the low side is -1 - i, across the high side 2 n - 1 - i
(the side lies half a spacing beyond the outermost points). Only ranks touching a side fill
it; a rank's owned width is at least the ghost width, so the mirrored points are its own.
"""

import numpy as np

#: sign of each displacement component in the mirror, per kind, for a side normal to x.
NORMAL_X_SIGNS = {"symmetry": (-1.0, 1.0), "clamped": (-1.0, -1.0)}
NORMAL_Y_SIGNS = {"symmetry": (1.0, -1.0), "clamped": (-1.0, -1.0)}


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
    if kind == "free":
        array[ghost] = 0.0
    elif signs is None:
        array[ghost] = array[source]
    else:
        array[ghost] = array[source] * np.asarray(signs[kind])


def fill_vector_frame(array, grid, kinds):
    """Displacement or velocity: mirror signs by side orientation and kind."""
    fill_frame(array, grid, kinds, NORMAL_X_SIGNS, NORMAL_Y_SIGNS)


def fill_scalar_frame(array, grid, kinds):
    """Dilatation, pressure, weighted volume: even mirror (free sides zero)."""
    fill_frame(array, grid, kinds)


def point_volumes(grid, kinds):
    """V_j over the local array: dx^2 for material (body or mirrored frame), 0 where absent."""
    vol = np.full(grid.local_shape, grid.dx * grid.dx)
    fill_scalar_frame(vol, grid, kinds)
    return vol
