"""The staggered step of the saturated solid (paper section 3.2).

Each step n: (1) the pressure p^{n+1} from the theta-method with the solid's displacement
increment u^n - u^{n-1} (a KSP solve); (2) the solid's acceleration
a^n = M^-1 (F_ext(t_n) - F_int(u^n) + F_p(p^{n+1})) (paper-notes item 7: the pressure is
solved first) and the central-difference update. F_p is the pressure's force through the
coupling chosen by the scene (paper Remark 1): ``fe`` uses the flow row's own Q (Q p), so
the coupled operator is symmetric and the step has an energy; ``pd`` uses the PD pressure
term of Eq. 2.14 (Q^PD p).
"""

from pdflow.explicit import CentralDifference, Snapshot


class StaggeredPoroelastic(CentralDifference):
    """Central differences for the solid, driven by the flow problem's pressure."""

    def __init__(self, grid, solid, loads, dt, stages, flow):
        super().__init__(grid, solid, loads, dt, stages)
        self.flow = flow
        self.alpha = flow.properties.biot
        self.use_pd_coupling = flow.properties.coupling == "pd"
        self.u_previous = self.u.duplicate()
        self.u.copy(self.u_previous)

    def internal_force(self):
        if self.use_pd_coupling:
            pressure = self.solid.ghosted_scalar(self.flow.pressure())
            return self.solid.force(self.u, pressure, self.alpha)
        return self.solid.force(self.u) + self.flow.fe_force_density()

    def advance(self, observe=None):
        with self.stages("Flow solve"):
            self.flow.step(self.u, self.u_previous)
        self.u.copy(self.u_previous)
        super().advance(observe)

    def snapshot(self, v_minus, v_plus):
        return PoroSnapshot(self, v_minus, v_plus)

    def destroy(self):
        self.u_previous.destroy()
        super().destroy()


class PoroSnapshot(Snapshot):
    """A snapshot that also shows the pressure paired with u^n (p^{n+1} of the scheme)."""

    def fields(self):
        fields = super().fields()
        fields["pressure"] = self.model.flow.pressure()
        return fields
