"""The pore-pressure field of a scene on the grid's decomposition: flow DMDA, matrices, the
theta-method solver, boundary conditions, and the two ways the pressure acts on the solid.

The flow DMDA has the material-point grid's sizes and ownership ranges (Q1 nodes are the
material points), so its global Vec is laid out like the solid's scalar DMDA and the
pressure reaches the PD kernel through the same halo exchange as the dilatation.
"""

import numpy as np
from petsc4py import PETSc

from pdflow.boundaries import NORMAL_X_SIGNS, NORMAL_Y_SIGNS
from pdflow.flow.assembly import FlowMatrices, side_nodes
from pdflow.flow.loads import add_point_source
from pdflow.flow.implicit import ImplicitCouplingStep
from pdflow.flow.frozen import FrozenThetaStep
from pdflow.flow.theta import ThetaStep
from pdflow.loads import mean_ramp_factor


def mirror_signs(solid_kinds):
    """The solid's mirror sides with their (u_x, u_y) signs, for the flow's mirror elements."""
    signs = {}
    for side, kind in solid_kinds.items():
        table = NORMAL_X_SIGNS if side in ("left", "right") else NORMAL_Y_SIGNS
        if kind in table:
            signs[side] = table[kind]
    return signs


def nodal_area(grid, mirrored):
    """Owned [j, i] share of the flow domain of each node, the row sums of a Q1 mass matrix
    with unit coefficient: dx^2 inside, half of it on a side without mirror elements (a
    quarter at a corner of two such sides)."""
    factors = []
    for (low, high), first, size, n in ((("left", "right"), grid.xs, grid.nx_local, grid.nx),
                                        (("bottom", "top"), grid.ys, grid.ny_local, grid.ny)):
        f = np.ones(size)
        for side, index in ((low, 0), (high, n - 1)):
            if side not in mirrored and first <= index < first + size:
                f[index - first] *= 0.5
        factors.append(f)
    fx, fy = factors
    return grid.dx * grid.dx * fy[:, None] * fx[None, :]


class FlowProblem:
    """p on the grid, advanced by ``step(u^n, u^{n-1})`` (Eq. 3.4.5, paper-notes item 6).

    The unknown is the excess over the in-situ pore pressure p0 (``flow.initial_pressure``),
    which an in-situ total stress -p0 I balances: what moves the solid, and what the health
    check and the solver see. The absolute pressure p0 + excess is what the outputs show and
    what a cavitation floor (``flow.min_pressure``) bounds."""

    def __init__(self, grid, properties, flow_scene, solid_kinds, dt, fractured=False,
                 content_form=False, implicit=None):
        self.grid, self.properties = grid, properties
        self.da = PETSc.DMDA().create(
            dim=2, sizes=(grid.nx, grid.ny), dof=1, stencil_width=1, stencil_type="box",
            ownership_ranges=grid.ownership_ranges(), comm=grid.comm)
        mirror = mirror_signs(solid_kinds)
        self.mirrored = set(mirror)
        self.matrices = FlowMatrices(self.da, grid.da_vector, grid.dx, properties.storage,
                                     properties.mobility, properties.biot, mirror=mirror,
                                     momentum_biot=properties.biot if fractured else None,
                                     lumped_storage=flow_scene["storage_matrix"] == "lumped",
                                     assembled_coupling=implicit is not None)
        rows = [side_nodes(self.da, side) for side, kind in flow_scene["boundaries"].items()
                if kind == "drained"]
        rows = np.unique(np.concatenate(rows)) if rows else np.zeros(0, dtype=PETSc.IntType)
        # coefficients that never change (no fracture) let the solver keep only what a
        # step needs
        self.initial_pressure = flow_scene["initial_pressure"]
        drained = flow_scene["drained_pressure"] - self.initial_pressure
        floor = flow_scene["min_pressure"] - self.initial_pressure
        floor = floor if np.isfinite(floor) else None
        cavitation_solve = flow_scene["cavitation"]
        if implicit is not None:                # (C, newmark_weights) of the implicit step
            factor, weights = implicit
            self.solver = ImplicitCouplingStep(
                self.matrices, dt, properties.theta, dirichlet_rows=rows,
                dirichlet_values=drained, floor=floor, content_form=content_form,
                factor=factor, cavitation_solve=cavitation_solve, weights=weights)
        elif fractured:
            self.solver = ThetaStep(self.matrices, dt, properties.theta, dirichlet_rows=rows,
                                    dirichlet_values=drained, floor=floor,
                                    content_form=content_form,
                                    cavitation_solve=cavitation_solve)
        else:
            self.solver = FrozenThetaStep(self.matrices, dt, properties.theta,
                                          dirichlet_rows=rows, dirichlet_values=drained,
                                          floor=floor, cavitation_solve=cavitation_solve)
        self.p = self.da.createGlobalVec()
        self.p.set(0.0)
        self.p.setValues(rows, np.full(rows.size, drained))
        self.p.assemble()
        self.solver.remember(self.p)
        self.dt = dt
        self.sources = [(source["start"], source["ramp"], self.point_source(source))
                        for source in flow_scene["sources"]]
        # the sum of the active sources (none without sources: 8 bytes a point saved)
        self.q = self.da.createGlobalVec() if self.sources else None
        self._factors = None
        self.force_vec = grid.da_vector.createGlobalVec()
        self.skeleton = None

    def point_source(self, source):
        """Nodal source vector of a constant point injection (volume rate per thickness)."""
        q = self.da.createGlobalVec()
        q.set(0.0)
        add_point_source(q, self.da, self.grid.dx, (0.0, 0.0), source["at"], source["rate"],
                         "bilinear")
        return q

    def source_factor(self, t, start, ramp):
        """A source's share of its rate over the step ending at t: a step source is on for
        the whole step once it has started; a ramped one gives its mean over the step, so
        the volume injected is the integral of its history."""
        if ramp <= 0.0:
            return 1.0 if start <= t else 0.0
        return mean_ramp_factor(t - self.dt, t, start, ramp)

    def source_vector(self, t):
        """The sum of the sources over the step ending at t, or None if none is on."""
        factors = tuple(self.source_factor(t, start, ramp) for start, ramp, _ in self.sources)
        if not any(factors):
            return None
        if factors != self._factors:
            self.q.set(0.0)
            for factor, (_, _, q) in zip(factors, self.sources):
                if factor > 0.0:
                    self.q.axpy(factor, q)
            self._factors = factors
        return self.q

    def step(self, u_now, u_previous, t, skeleton=None):
        """p^n -> p^{n+1} from the solid's displacement increment u^n - u^{n-1} (under the
        implicit coupling u* - u^n, ``ImplicitCouplingStep``; or the
        skeleton's volume change ``skeleton`` over the step, a [j, i] array), with the
        sources active over the step ending at t."""
        if skeleton is not None:
            if self.skeleton is None:
                self.skeleton = self.da.createGlobalVec()
            self.grid.scalar_array(self.skeleton)[...] = skeleton
        return self.solver.step(self.p, self.source_vector(t), u_now, u_previous,
                                skeleton=None if skeleton is None else self.skeleton)

    def update_elements(self, changed, u_start, **coefficients):
        """Give the elements marked in ``changed`` new coefficients (FlowMatrices.update);
        under the content form the next step pays the content this changes, with
        p^n and the displacement the step's increment starts from (``u_start``: u^{n-1}, or
        u^n under the implicit coupling). Returns the number of changed elements."""
        solver = self.solver
        content = None
        if solver.content_stored is not None:
            content = (self.p, u_start, solver.content_stored, solver.content_skeleton)
        n = self.matrices.update(changed, content=content, **coefficients)
        if n and content is not None:
            solver.content_changed()
        return n

    def pressure(self):
        """Owned excess pressure p - p0 as a [j, i] view."""
        return self.grid.scalar_array(self.p)

    def absolute_pressure(self):
        """Owned pore pressure p0 + excess (the view itself when p0 = 0)."""
        excess = self.pressure()
        return excess if self.initial_pressure == 0.0 else excess + self.initial_pressure

    def vapour(self):
        """Owned vapour volume of each node under a cavitation floor, a [j, i] view."""
        return self.solver.vapour.reshape(self.grid.ny_local, self.grid.nx_local)

    def previous_pressure(self):
        """Owned p^{n-1} as a [j, i] view (the solver's extrapolation reads it)."""
        return self.grid.scalar_array(self.solver.p_previous)

    def nodal_area(self):
        """Owned [j, i] share of the flow domain of each node (``nodal_area``)."""
        return nodal_area(self.grid, self.mirrored)

    def fe_force_density_of(self, p):
        """Q p / V for a pressure vector p (``fe_force_density``), in the force's array."""
        self.matrices.pressure_force(p, self.force_vec)
        force = self.grid.vector_array(self.force_vec)
        return np.divide(force, self.grid.dx * self.grid.dx, out=force)   # in place

    def fe_force_density(self):
        """Q p / V: the pressure's force density through the FE coupling matrix, [j, i, c].

        The momentum row of Eq. 3.1.11 reads M a = ... + Q p (paper-notes item 5): pore
        pressure pushes the skeleton apart; Q p is a nodal force per unit thickness. In a
        fractured body the momentum row keeps alpha_f = 1 in the fracture domain (the fluid in
        the crack loads its faces) while the flow row drops the volumetric coupling there.
        """
        return self.fe_force_density_of(self.p)

    def destroy(self):
        self.solver.destroy()
        self.matrices.destroy()
        for _, _, q in self.sources:
            q.destroy()
        for obj in (self.p, self.q, self.force_vec, self.skeleton, self.da):
            if obj is None:
                continue
            obj.destroy()
