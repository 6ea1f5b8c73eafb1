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

Carter's estimate holds where the diffusion length sqrt(c t) is much smaller than the crack
(results give sqrt(c t_end) / crack length); beyond it the flow round the tip is
two-dimensional, which the run has and the estimate lacks (docs/kgd.md).
"""

import math
import os

import numpy as np

from pdflow import parallel
from pdflow.analysis import fracture_exact, plots
from pdflow.observers.base import Observer

FIGURE = "leak_off.png"


class LeakOff(Observer):
    """``crack``: the run's Crack observer (sampled before this one), whose main crack says
    which columns have faces; ``storage`` s_r [1/Pa], ``mobility`` k / mu [m^2/(Pa s)]."""

    name = "leak_off"
    reserved = ("volume_leaked", "volume_leaked_carter")

    def __init__(self, comm, grid, flow, rows, crack, storage, mobility):
        self.comm, self.grid, self.flow, self.rows, self.crack = comm, grid, flow, rows, crack
        self.storage, self.mobility = float(storage), float(mobility)
        self.area = flow.nodal_area()
        self.face = np.zeros(grid.nx)            # each column's face pressure counted so far
        self.jump_times, self.jumps = [], []     # Duhamel's steps: when, and their sum
        self.last_time = 0.0

    @property
    def columns(self):
        return ["volume_leaked", "volume_leaked_carter"]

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
        return [leaked, self.carter(t)]

    def carter(self, t):
        """Both faces of every faced column, each dx long."""
        return 2.0 * self.grid.dx * fracture_exact.carter_leaked(
            t, self.jump_times, self.jumps, self.storage, self.mobility)

    def results(self, history):
        leaked = float(history.column("volume_leaked")[-1])
        carter = float(history.column("volume_leaked_carter")[-1])
        t = float(history.column("time")[-1])
        crack = float(history.column("crack_length")[-1])
        diffusion = math.sqrt(self.mobility / self.storage * t)
        injected = float(history.column("volume_injected")[-1])
        return {"leak_off": {
            "leaked": leaked, "carter": carter,
            "leaked_over_carter": leaked / carter if carter else None,
            "leaked_over_injected": leaked / injected if injected else None,
            "diffusion_length": diffusion,
            "diffusion_over_crack": diffusion / crack if crack else None}}

    def describe(self, results):
        r = results["leak_off"]
        line = f"leaked {r['leaked']:.4g} m^2"
        if r["leaked_over_injected"] is not None:
            line += f" ({r['leaked_over_injected']:.3g} of the injected)"
        if r["leaked_over_carter"] is not None:
            line += f", {r['leaked_over_carter']:.4g} x Carter's {r['carter']:.4g}"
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

