"""The grid of material points and its parallel decomposition (PETSc DMDA).

Material points sit at the cell centres of a regular grid of spacing dx over
[0, width] x [0, height]: point (i, j) at ((i + 1/2) dx, (j + 1/2) dx). A 2D DMDA with a BOX
stencil of width ceil(m_r) holds them; its boundary type is GHOSTED so that every rank's
local array carries the same ghost frame on all four sides, the outer frame being filled by
the boundary conditions (pdflow.boundaries), not by neighbours. Scalar fields live on a
second DMDA with the same ownership ranges, so a Vec of one can be read as the other's and
a flow DMDA (Q1 nodes = material points) can reuse them.

Local arrays are numpy views indexed [j, i] (row y, column x; x fastest in memory), with
the owned block at ``grid.owned``.
"""

import numpy as np
from petsc4py import PETSc

from pdflow.errors import SceneError


class Grid:
    """The DMDAs, ownership and geometry of one rank's part of the material-point grid."""

    def __init__(self, comm, nx, ny, dx, ghost, ranks_along="auto"):
        if nx < ghost or ny < ghost:
            raise ValueError("the grid is smaller than its ghost width")
        self.comm = comm
        self.nx, self.ny, self.dx, self.ghost = nx, ny, dx, ghost
        self.da_vector = PETSc.DMDA().create(
            dim=2, sizes=(nx, ny), dof=2, stencil_width=ghost, stencil_type="box",
            boundary_type=("ghosted", "ghosted"),
            proc_sizes=process_grid(ranks_along, comm.Get_size(), nx, ny, ghost), comm=comm)
        self.da_scalar = self.da_vector.duplicate(dof=1)
        (self.xs, self.xe), (self.ys, self.ye) = self.da_vector.getRanges()
        g = ghost
        self.owned = (slice(g, g + self.ny_local), slice(g, g + self.nx_local))
        self.local_shape = (self.ny_local + 2 * g, self.nx_local + 2 * g)
        self.touches = {"left": self.xs == 0, "right": self.xe == nx,
                        "bottom": self.ys == 0, "top": self.ye == ny}

    @classmethod
    def from_scene(cls, comm, domain, dx, ghost, ranks_along="auto"):
        nx = int(round(domain["width"] / dx))
        ny = int(round(domain["height"] / dx))
        return cls(comm, nx, ny, dx, ghost, ranks_along)

    @property
    def nx_local(self):
        return self.xe - self.xs

    @property
    def ny_local(self):
        return self.ye - self.ys

    @property
    def points(self):
        return self.nx * self.ny

    @property
    def ownership(self):
        """(xs, xe, ys, ye) of this rank's owned block."""
        return self.xs, self.xe, self.ys, self.ye

    def ownership_ranges(self):
        """Ownership ranges to give a further DMDA (the flow unknowns) the same layout."""
        return self.da_vector.getOwnershipRanges()

    def local_coordinates(self):
        """(x, y) of every point of the local (ghosted) array, outer frame included."""
        g = self.ghost
        i = np.arange(self.xs - g, self.xe + g)
        j = np.arange(self.ys - g, self.ye + g)
        return np.meshgrid((i + 0.5) * self.dx, (j + 0.5) * self.dx)

    def owned_coordinates(self):
        x, y = self.local_coordinates()
        return x[self.owned], y[self.owned]

    def owned_index(self, x, y):
        """(j, i) in the owned block of the point nearest (x, y), or None if another rank has it."""
        i = min(max(int(np.floor(x / self.dx)), 0), self.nx - 1)
        j = min(max(int(np.floor(y / self.dx)), 0), self.ny - 1)
        if self.xs <= i < self.xe and self.ys <= j < self.ye:
            return j - self.ys, i - self.xs
        return None

    def vector_array(self, vec):
        """A local or global Vec of the vector DMDA as a [j, i, component] array view."""
        shape = self.local_shape if vec.getLocalSize() > 2 * self.ny_local * self.nx_local \
            else (self.ny_local, self.nx_local)
        return vec.getArray().reshape(shape + (2,))

    def scalar_array(self, vec):
        """A local or global Vec of the scalar DMDA as a [j, i] array view."""
        shape = self.local_shape if vec.getLocalSize() > self.ny_local * self.nx_local \
            else (self.ny_local, self.nx_local)
        return vec.getArray().reshape(shape)

    def destroy(self):
        self.da_scalar.destroy()
        self.da_vector.destroy()


def process_grid(ranks_along, size, nx, ny, ghost):
    """DMDA process grid of ``grid.ranks_along``: PETSc's near-square one for ``auto``, else
    every rank a strip across the whole grid, so that the cuts run along the other axis."""
    if ranks_along == "auto":
        return None
    points = {"x": nx, "y": ny}[ranks_along]
    if points < size * ghost:
        raise SceneError(f"grid.ranks_along = {ranks_along} gives each of {size} ranks "
                         f"{points // size} columns of points along {ranks_along}, fewer than "
                         f"the ghost width {ghost}: allowed are at most {points // ghost} "
                         "ranks, or grid.ranks_along = auto")
    return (size, 1) if ranks_along == "x" else (1, size)
