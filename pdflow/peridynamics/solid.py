"""The peridynamic solid on a rank: halo exchanges and boundary frames around the kernel.

``Solid.force(u)`` takes the displacement as a global Vec of the vector DMDA and returns the
internal force density at the owned points: one halo exchange of u, the dilatation pass, one
halo exchange of the dilatation, the force pass. The kernel itself (``osb``) knows nothing
of MPI; this class knows nothing of time.
"""

import numpy as np

from pdflow import boundaries
from pdflow.peridynamics import osb


class Solid:
    """Family, material, point volumes and weighted volumes of one rank, with work vectors."""

    def __init__(self, grid, family, material, boundary_kinds):
        self.grid, self.family, self.material = grid, family, material
        self.kinds = dict(boundary_kinds)
        self.vol = boundaries.point_volumes(grid, self.kinds)
        self.u_local = grid.da_vector.createLocalVec()
        self.scalar_global = grid.da_scalar.createGlobalVec()
        self.scalar_local = grid.da_scalar.createLocalVec()
        self.m_owned = osb.weighted_volume(self.vol, family, grid.owned)
        self.inv_m = osb.inverse_weighted_volume(self.ghosted_scalar(self.m_owned))
        self.theta = np.zeros(grid.local_shape)

    def ghosted_scalar(self, owned_values):
        """Exchange halos of an owned scalar field and fill its boundary frame; a new array."""
        grid = self.grid
        grid.scalar_array(self.scalar_global)[...] = owned_values
        grid.da_scalar.globalToLocal(self.scalar_global, self.scalar_local)
        ghosted = grid.scalar_array(self.scalar_local).copy()
        boundaries.fill_scalar_frame(ghosted, grid, self.kinds)
        return ghosted

    def ghosted_displacement(self, u_global):
        """Halo exchange of u and its boundary frame, as a [j, i, c] view of the local Vec."""
        self.grid.da_vector.globalToLocal(u_global, self.u_local)
        u = self.grid.vector_array(self.u_local)
        boundaries.fill_vector_frame(u, self.grid, self.kinds)
        return u

    def dilatation(self, u_ghosted, bonds=None):
        return osb.dilatation(u_ghosted, self.vol, self.m_owned, self.family, self.grid.owned,
                              bonds)

    def force(self, u_global, pressure=None, alpha=0.0, bonds=None):
        """Internal force density (N/m^3) at the owned points for displacement ``u_global``."""
        u = self.ghosted_displacement(u_global)
        self.theta = self.ghosted_scalar(self.dilatation(u, bonds))
        return osb.internal_force(u, self.vol, self.theta, self.inv_m, self.material,
                                  self.family, self.grid.owned, pressure, alpha, bonds)

    def strain_energy_density(self, u_global, bonds=None):
        """W at the owned points (Eq. 2.5)."""
        u = self.ghosted_displacement(u_global)
        theta = self.dilatation(u, bonds)
        return osb.strain_energy_density(u, self.vol, theta, self.m_owned, self.material,
                                         self.family, self.grid.owned, bonds)

    def strain_energy_density_of_last_force(self, bonds=None):
        """W at the displacement of the last ``force`` call, reusing its halo and dilatation."""
        u = self.grid.vector_array(self.u_local)
        return osb.strain_energy_density(u, self.vol, self.theta[self.grid.owned], self.m_owned,
                                         self.material, self.family, self.grid.owned, bonds)

    def destroy(self):
        for vec in (self.u_local, self.scalar_global, self.scalar_local):
            vec.destroy()
