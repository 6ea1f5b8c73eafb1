"""The staggered step of the saturated solid (paper section 3.2).

Each step n: (1) the pressure p^{n+1} from the theta-method with the solid's displacement
increment u^n - u^{n-1} (a KSP solve); (2) the solid's acceleration
a^n = M^-1 (F_ext(t_n) - F_int(u^n) + F_p(p^{n+1})) (paper-notes item 7: the pressure is
solved first) and the central-difference update. F_p is the pressure's force through the
coupling chosen by the scene (paper Remark 1): ``fe`` uses the flow row's own Q (Q p), so
the coupled operator is symmetric and the step has an energy; ``pd`` uses the PD pressure
term of Eq. 2.14 (Q^PD p); ``pd-symmetric`` uses Q^PD too and puts its transpose in the flow
row: the skeleton's volume change alpha A (theta^n - theta^{n-1}) of each node (A its share
of the flow domain, theta the PD dilatation), the pressure in Eq. 2.14 weighted by A / V so
that the two rows are exact transposes at the sides too.
"""

import numpy as np

from pdflow.explicit import CentralDifference, Snapshot
from pdflow.flow import domains


class StaggeredPoroelastic(CentralDifference):
    """Central differences for the solid, driven by the flow problem's pressure."""

    def __init__(self, grid, solid, loads, dt, stages, flow, damping=0.0):
        super().__init__(grid, solid, loads, dt, stages, damping)
        self.flow = flow
        self.alpha = flow.properties.biot
        self.use_pd_coupling = flow.properties.coupling in ("pd", "pd-symmetric")
        self.symmetric = flow.properties.coupling == "pd-symmetric"
        # A / V of each node: 1 inside, 1/2 on a side without mirror (1/4 at such a corner)
        self.area_share = flow.nodal_area() / (grid.dx * grid.dx) if self.symmetric else None
        self.u_previous = self.u.duplicate()
        self.u.copy(self.u_previous)

    def health_fields(self):
        """The pressure first: a step solves it before it moves the solid."""
        return {"pressure": self.flow.pressure(), **super().health_fields()}

    def internal_force(self):
        if self.use_pd_coupling:
            p = self.flow.pressure()
            pressure = self.solid.ghosted_scalar(p * self.area_share if self.symmetric else p)
            return self.solid.force(self.u, pressure, self.alpha)
        f = self.solid.force(self.u)
        pressure = self.flow.fe_force_density()
        if self.power is not None:
            self._pressure_force = pressure   # the flow's force array: rewritten next step
        f += pressure
        return f

    def pressure_force_density(self):
        return self._pressure_force if self.power is not None else None

    def advance(self, observe=None):
        with self.stages("Flow solve"):
            skeleton = self.skeleton_volume_change() if self.symmetric else None
            self.flow.step(self.u, self.u_previous, self.t + self.dt, skeleton)
        self.u.copy(self.u_previous)
        super().advance(observe)

    def skeleton_volume_change(self):
        """alpha A (theta(u^n) - theta(u^{n-1})) at the owned nodes: the transpose of the
        PD pressure force, with the bonds intact now. Leaves the solid's halo at u^n, which
        the force pass of this step ghosts again."""
        solid = self.solid
        before = solid.dilatation(solid.ghosted_displacement(self.u_previous)).copy()
        now = solid.dilatation(solid.ghosted_displacement(self.u))
        return self.alpha * self.grid.dx * self.grid.dx * self.area_share * (now - before)

    def content_start(self):
        """The displacement the flow row's increment starts from (u^{n-1}: the step reads
        u^n - u^{n-1}), where a change of domain's content jump is taken."""
        return self.u_previous

    def snapshot(self, v_minus, v_plus):
        return PoroSnapshot(self, v_minus, v_plus)

    def state(self):
        state = super().state()
        state["nodes"].update(u_previous=self.grid.vector_array(self.u_previous),
                              pressure=self.flow.pressure(),
                              pressure_previous=self.flow.previous_pressure())
        if self.flow.solver.vapour is not None:
            state["nodes"]["vapour"] = self.flow.vapour()
        if self.flow.solver.power is not None:
            state["nodes"].update((name, self.grid.scalar_array(vec)) for name, vec
                                  in self.flow.solver.power.state_vectors().items())
        return state

    def resume(self, step_index):
        super().resume(step_index)
        if self.flow.solver.power is not None:
            self.flow.solver.power.resumed(step_index)
        # A step leaves the solid's halo at u^{n-1} (its force pass), and the next step's
        # damage-to-flow update reads the crack aperture there.
        self.solid.ghosted_displacement(self.u_previous)

    def destroy(self):
        self.u_previous.destroy()
        super().destroy()


class FracturedPoroelastic(StaggeredPoroelastic):
    """The staggered step of a breaking saturated solid: before each pressure solve, damage
    and crack opening update the flow's element coefficients (``DamageToFlow``)."""

    def __init__(self, grid, solid, loads, dt, stages, flow, damage_to_flow, damping=0.0):
        super().__init__(grid, solid, loads, dt, stages, flow, damping)
        self.damage_to_flow = damage_to_flow

    def advance(self, observe=None):
        with self.stages("Flow assembly"):
            self.damage_to_flow.update(self.step_index, self.content_start())
        super().advance(observe)

    def checkpointed(self):
        """A restarted run rebuilds its flow system from the checkpointed matrices, which an
        incremental update matches to rounding only: this one rebuilds at the next step
        too, so that both continue bit for bit."""
        self.flow.solver.rebuild_next()

    def state(self):
        state = super().state()
        for group, arrays in self.damage_to_flow.state().items():
            state[group].update(arrays)
        return state

    def resume(self, step_index):
        super().resume(step_index)
        self.damage_to_flow.resumed()


class ImplicitPoroelastic(StaggeredPoroelastic):
    """The coupling implicit in the pressure step (``flow.coupling_step: implicit``,
    docs/design.md), beside the paper's staggered step. p^k is the pressure paired with u^k
    (its flow row's increment is u^k - u^{k-1}); the momentum row at n takes Newmark's average
    p_bar = (p^{n+1} + 2 p^n + p^{n-1}) / 4, so that the undrained stiffness is integrated by
    the trapezoidal rule (no bound on dt from it, no numerical damping) and the explicit step
    faces the drained solid only. A step: the solid's force at u^n and the known part of
    p_bar's force, the prediction u*, the pressure solve (``ImplicitCouplingStep``), then the
    force of p^{n+1} / 4. ``flow.coupling_gamma`` > 1/2 takes the damped members of
    Newmark's family instead (the flow step's ``weights``, ``newmark_weights``)."""

    def __init__(self, grid, solid, loads, dt, stages, flow, damping=0.0):
        super().__init__(grid, solid, loads, dt, stages, flow, damping)
        self.weights = flow.solver.weights            # (beta, b, c): one source for both rows
        self.u_star = self.u.duplicate()
        self.p_known = flow.p.duplicate()
        self._solving = False

    @staticmethod
    def coupling_factor(dt, rho, dx, damping, beta):
        """C of u^{n+1} = u* + C Q p^{n+1}: the central difference's dt^2 / rho per unit
        volume dx^2, with the damped step's 1 / (1 + c dt / 2) and beta, the weight of
        p^{n+1}."""
        return beta * dt * dt / ((1.0 + 0.5 * damping * dt) * rho * dx * dx)

    def internal_force(self):
        if not self._solving:
            # a force outside a step (the start, an observation): the pressure as it stands
            return super().internal_force()
        return self.solid.force(self.u)

    def complete_force(self, f):
        """In a step: the known part of p_bar's force, the solve, then p^{n+1}'s share."""
        if not self._solving:
            return
        with self.stages("Flow solve"):
            known = self.flow.fe_force_density_of(self._known_pressure())
            f += known
            if self.power is not None:
                np.copyto(self._step_pressure_force, known)
            self._solve_pressure(f)
            share = self.flow.fe_force_density()
            f += np.multiply(share, self.weights[0], out=share)
            if self.power is not None:
                self._step_pressure_force += share
                self._pressure_force = self._step_pressure_force

    def track_power(self):
        """The step's pressure force is p_bar's, summed apart for the pressure's work."""
        super().track_power()
        self._step_pressure_force = np.zeros_like(self.v_half)

    def _known_pressure(self):
        """b p^n + c p^{n-1}, p_bar less its p^{n+1} share (the solver holds p^{n-1})."""
        known = self.p_known
        _, b, c = self.weights
        known.set(0.0)
        known.maxpy([b, c], [self.flow.p, self.flow.solver.p_previous])
        return known

    def _solve_pressure(self, f):
        """p^{n+1}, with the prediction u* - u^n = dt ((1 - h) v^{n-1/2} + dt (f + b) / rho) /
        (1 + h), h = c dt / 2, f holding the known part of the pressure's force."""
        half = 0.5 * self.damping * self.dt
        star = self.grid.vector_array(self.u_star)   # built in place (one temporary if damped)
        np.add(f, self.loads.body_force(self.t), out=star)
        star *= self.dt / self.rho
        star += self.v_half if half == 0.0 else (1.0 - half) * self.v_half
        star *= self.dt / (1.0 + half)
        star += self.displacement()
        self.flow.step(self.u_star, self.u, self.t + self.dt)

    def content_start(self):
        return self.u

    def advance(self, observe=None):
        """The staggered step's order without its solve first: the solve is in the force."""
        self.u.copy(self.u_previous)
        self._solving = True
        try:
            CentralDifference.advance(self, observe)
        finally:
            self._solving = False

    def destroy(self):
        self.u_star.destroy()
        self.p_known.destroy()
        super().destroy()


class ImplicitFracturedPoroelastic(FracturedPoroelastic, ImplicitPoroelastic):
    """The implicit coupling in a breaking solid: damage and opening update the flow's
    elements before each step (``FracturedPoroelastic``), the content form's jump taken at
    u^n, where the implicit step's increment starts."""


class PoroSnapshot(Snapshot):
    """A snapshot that also shows the pore pressure paired with u^n (p^{n+1} of the
    scheme), absolute (the in-situ pressure included)."""

    def compute(self, name):
        if name == "pressure":
            return self.model.flow.absolute_pressure()
        return super().compute(name)


class DamageToFlow:
    """Damage and crack opening change the flow (paper section 2.3): every ``every`` steps,
    the elements' domains, aperture and properties are recomputed and the flow matrices are
    updated where, and only where, an element's properties changed."""

    def __init__(self, grid, solid, flow, props, line_y, every, band=None):
        """``band``: (y_low, y_high), where damage can be (a crack path's line with a
        horizon either side), or None for the whole body: the elements outside never
        change, and a step reads only the element rows that touch it."""
        self.grid, self.solid, self.flow, self.props = grid, solid, flow, props
        self.every = every
        (i0, i1), (j0, j1) = flow.matrices.element_ranges
        self.shape = flow.matrices.element_shape
        j = np.arange(j0, j1)
        lower, upper = (j + 0.5) * grid.dx, (j + 1.5) * grid.dx
        inside = np.ones(j.size, dtype=bool) if band is None else \
            (lower <= band[1]) & (upper >= band[0])
        first, last = (np.flatnonzero(inside)[[0, -1]] if inside.any() else (0, -1))
        self.rows = slice(int(first), int(last) + 1)
        self.offset = (j0 - grid.ys + self.rows.start, i0 - grid.xs)
        self.band_shape = (self.rows.stop - self.rows.start, self.shape[1])
        straddles = (lower < line_y) & (upper > line_y) if line_y is not None else \
            np.zeros(j.size, dtype=bool)
        self.straddles = np.broadcast_to(straddles[self.rows, None], self.band_shape)

    def update(self, step_index, u_start):
        """New element coefficients from damage and aperture, every ``every`` steps;
        u_start: the displacement the step's flow increment starts from, for the content
        form's jump."""
        if step_index % self.every:
            return 0
        g, rows = self.grid.ghost, self.rows
        phi = self.solid.ghosted_scalar(self.solid.damage())
        phi_e = domains.element_damage(phi, *self.offset, self.band_shape, g)
        u_y = self.grid.vector_array(self.solid.u_local)[..., 1]
        aperture = domains.straddling_aperture(u_y, *self.offset, self.band_shape, g,
                                               self.straddles)
        m = self.flow.matrices
        new = dict(zip(("storage", "mobility", "biot", "momentum_biot"),
                       domains.element_properties(phi_e, aperture, self.props)))
        changed = np.zeros(self.shape, dtype=bool)
        for name, values in new.items():
            changed[rows] |= values != getattr(m, name)[rows]
        coefficients = {}
        for name, values in new.items():
            full = getattr(m, name).copy()
            full[rows] = values
            coefficients[name] = full
        return self.flow.update_elements(changed, u_start, **coefficients)

    def state(self):
        """The element coefficients damage has changed and the matrices built from them (in
        the groups of ``StaggeredPoroelastic.state``): reassembling from the coefficients
        would round differently from the updates that made the matrices."""
        m = self.flow.matrices
        names = ["storage", "mobility", "biot"]
        if m.momentum_biot is not None:
            names.append("momentum_biot")
        matrices = m.matrices()
        return {"elements": {name: getattr(m, name) for name in names},
                "matrices": {name: (mat, m.da_p) for name, mat in matrices.items()}}

    def resumed(self):
        """The matrices were overwritten from a checkpoint: solvers must rebuild on them."""
        self.flow.matrices.overwritten()
