"""The fluid that leaks from a crack into a permeable rock, against Carter's one-dimensional
estimate for the same rock, the same crack history and the same crack pressure.

``volume_leaked`` is the fluid the rock's pores hold, s_r times the integral of the pore
pressure over the body (1^T M p with the Q1 mass matrix): with alpha_r = 0 the rock's fluid
content is s_r p, so this is the fluid that left the crack (the film's own compression
a / K_w is not in it). ``volume_leaked_carter`` is what the crack's faces would have lost by
diffusion normal to them alone, into a half-space of storage s_r and diffusivity
c = k / (mu s_r): a face whose pressure rises by dp at time tau has lost
2 dp sqrt(k s_r (t - tau) / (pi mu)) per unit area at t (Carter's sqrt(t) law, Duhamel's sum
for a pressure that changes: ``fracture_exact.carter_leaked``), each column of the main
crack from the update at which the crack reached it, both faces. The face pressure of a
column is the mean of its nodes either side of the line, sampled at each history step and
changed at the midpoint between samples.

In a poroelastic rock (alpha_r > 0) the rock's fluid content is s_r p + alpha_r eps_v, and
``volume_leaked`` adds the skeleton's term: alpha_r chi_r int div u over the elements, chi_r
their reservoir share (Eq. 2.2.6; the fracture share's alpha_f = 1 is the crack's). Carter's
estimate is then the uniaxial-strain one (``fracture_exact.carter_poroelastic``): storage
s_r + alpha_r^2 / M, and (1 - gamma) of the face pressure, gamma the loading efficiency;
``volume_leaked_carter_rigid`` keeps the rigid skeleton's (storage s_r) beside it.

Carter's estimate holds where the diffusion length sqrt(c t) is much smaller than the crack
(results give sqrt(c t_end) / crack length); beyond it the flow round the tip is
two-dimensional, which the run has and the estimate lacks (docs/kgd.md).
"""

import math
import os

import numpy as np

from pdflow import parallel
from pdflow.analysis import fracture_exact, plots
from pdflow.flow.stencil import Q1Coupling
from pdflow.observers.base import Observer

FIGURE = "leak_off.png"


class LeakOff(Observer):
    """``crack``: the run's Crack observer (sampled before this one), whose main crack says
    which columns have faces; ``storage`` s_r [1/Pa], ``mobility`` k / mu [m^2/(Pa s)];
    ``biot`` alpha_r < 1 and ``constrained_modulus`` M [Pa] of the drained skeleton."""

    name = "leak_off"
    reserved = ("volume_leaked", "volume_leaked_carter", "volume_leaked_carter_rigid")

    def __init__(self, comm, grid, flow, rows, crack, storage, mobility, biot=0.0,
                 constrained_modulus=None):
        self.comm, self.grid, self.flow, self.rows, self.crack = comm, grid, flow, rows, crack
        self.storage, self.mobility = float(storage), float(mobility)
        self.biot = float(biot)
        self.area = flow.nodal_area()
        self.face = np.zeros(grid.nx)            # each column's face pressure counted so far
        self.jump_times, self.jumps = [], []     # Duhamel's steps: when, and their sum
        self.last_time = 0.0
        self.storage_1d, self.efficiency = self.storage, 0.0
        self.coupling = self._skeleton = None
        if self.biot > 0.0:
            self.storage_1d, self.efficiency = fracture_exact.carter_poroelastic(
                self.storage, self.biot, constrained_modulus)
            m = flow.matrices
            self.coupling = Q1Coupling(m.da_p, m.da_u, m.dx, m.mirror, m.element_ranges)
            self._skeleton = m.da_p.createGlobalVec()

    @property
    def columns(self):
        rigid = ["volume_leaked_carter_rigid"] if self.biot > 0.0 else []
        return ["volume_leaked", "volume_leaked_carter"] + rigid

    def face_pressure(self):
        """Per global column, the mean pressure of its two nodes either side of the line."""
        grid = self.grid
        local = np.zeros(grid.nx)
        p = self.flow.pressure()
        for row in self.rows:
            if grid.ys <= row < grid.ye:
                local[grid.xs:grid.xs + grid.nx_local] += 0.5 * p[row - grid.ys]
        return parallel.total(self.comm, local)

    def sample(self, snapshot):
        t = snapshot.t
        n_faced = int(round(self.crack.tracker.length() / self.grid.dx))
        target = np.zeros_like(self.face)
        target[:n_faced] = self.face_pressure()[:n_faced]
        jump = float((target - self.face).sum())
        if jump != 0.0:
            self.jump_times.append(0.5 * (self.last_time + t))
            self.jumps.append(jump)
        self.face, self.last_time = target, t
        leaked = self.storage * parallel.total(
            self.comm, float(np.sum(self.area * self.flow.pressure())))
        if self.biot == 0.0:
            return [leaked, self.carter(t)]
        # u_previous is the u^n the step's solve paired with p^{n+1}, during a step and after
        leaked += self.skeleton_content(snapshot.model.u_previous)
        return [leaked, (1.0 - self.efficiency) * self.carter(t, self.storage_1d),
                self.carter(t)]

    def skeleton_content(self, u):
        """alpha_r int chi_r div u over the body: the rock's skeleton term of its content. With
        alpha_e = chi_r alpha_r + chi_f of the momentum row, alpha_r chi_r is
        alpha_r (1 - alpha_e) / (1 - alpha_r)."""
        m = self.flow.matrices
        rock = self.biot * (1.0 - m.momentum_biot) / (1.0 - self.biot)
        self.coupling.divergence(u, rock, self._skeleton, key=("rock_biot", m.revision))
        return self._skeleton.sum()

    def carter(self, t, storage=None):
        """Both faces of every faced column, each dx long; the rock's storage s_r unless
        given."""
        return 2.0 * self.grid.dx * fracture_exact.carter_leaked(
            t, self.jump_times, self.jumps, self.storage if storage is None else storage,
            self.mobility)

    def results(self, history):
        leaked = float(history.column("volume_leaked")[-1])
        carter = float(history.column("volume_leaked_carter")[-1])
        t = float(history.column("time")[-1])
        crack = float(history.column("crack_length")[-1])
        diffusion = math.sqrt(self.mobility / self.storage_1d * t)
        injected = float(history.column("volume_injected")[-1])
        found = {
            "leaked": leaked, "carter": carter,
            "leaked_over_carter": leaked / carter if carter else None,
            "leaked_over_injected": leaked / injected if injected else None,
            "diffusion_length": diffusion,
            "diffusion_over_crack": diffusion / crack if crack else None}
        if self.biot > 0.0:
            rigid = float(history.column("volume_leaked_carter_rigid")[-1])
            found.update(storage_1d=self.storage_1d, loading_efficiency=self.efficiency,
                         carter_rigid=rigid,
                         leaked_over_carter_rigid=leaked / rigid if rigid else None)
        return {"leak_off": found}

    def describe(self, results):
        r = results["leak_off"]
        line = f"leaked {r['leaked']:.4g} m^2"
        if r["leaked_over_injected"] is not None:
            line += f" ({r['leaked_over_injected']:.3g} of the injected)"
        if r["leaked_over_carter"] is not None:
            line += f", {r['leaked_over_carter']:.4g} x Carter's {r['carter']:.4g}"
        if r.get("leaked_over_carter_rigid") is not None:
            line += (f" (poroelastic, loading efficiency {r['loading_efficiency']:.3g}; "
                     f"{r['leaked_over_carter_rigid']:.4g} x a rigid skeleton's)")
        if r["diffusion_over_crack"] is not None:
            line += f"; diffusion length sqrt(c t) = {r['diffusion_over_crack']:.3g} x crack"
        return [line]

    def plot(self, outdir, history):
        plots.plot_leak_off(os.path.join(outdir, FIGURE), history.column("time"),
                            history.column("volume_leaked"),
                            history.column("volume_leaked_carter"))

    def state(self):
        return {"face": self.face.tolist(), "jump_times": list(self.jump_times),
                "jumps": list(self.jumps), "last_time": self.last_time}

    def restore(self, state):
        self.face = np.array(state["face"])
        self.jump_times, self.jumps = list(state["jump_times"]), list(state["jumps"])
        self.last_time = float(state["last_time"])

