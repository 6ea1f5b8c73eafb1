"""Kinetic and strain energy of the solid, and the loads' work where it is known in closed
form: history columns, and ``results.energy`` saying what the energy measures here.

The scheme conserves E = K + U up to round-off for a linear free body, and
E(t) - E(0) = W_ext(t) exactly for constant loads, with W_ext = sum_i V b_i . u_i when every
load acts from t = 0 (u(0) = 0). So a free run reports its drift, a dry run loaded from
t = 0 its balance, and any other run the reason why neither is a check (``measure``).
"""

import os

import numpy as np

from pdflow import parallel
from pdflow.analysis import plots
from pdflow.observers.base import Observer


FIGURE = "energy.png"


def measure(loaded, saturated, fluid_driven, loads_from_start, fractured, damped=False):
    """(what the energy result measures: "drift", "balance" or None, the note saying how or
    why not)."""
    if damped:
        return None, ("damped (material.damping): the damping dissipates energy, which is not "
                      "tracked")
    if not loaded and not fluid_driven:
        note = "no load or source: E = kinetic + strain energy is conserved; " \
               "max_relative_drift = max |E - E(0)| / max |E|"
        if saturated:
            note += " (saturated: the solid also exchanges energy with the pore fluid " \
                    "and Darcy flow dissipates it, so the drift is not the scheme's alone)"
        return "drift", note
    if fluid_driven:
        return None, ("driven by the pore fluid (sources or drained pressure): the work done "
                      "on the solid is the pressure's, which is not tracked")
    if saturated:
        return None, ("saturated: the pore pressure works on the solid and Darcy flow "
                      "dissipates, so the solid's energy is not balanced by the loads' work "
                      "alone (external_work_final is the loads' work)")
    if not loads_from_start:
        return None, ("a load switches on after t = 0 or rises over a ramp: its work would "
                      "need u over its history, which is not kept")
    note = ("loaded: the energy grows by the loads' work; max_relative_imbalance = "
            "max |E - E(0) - W_ext| / max |E|, W_ext = sum V b . u")
    if fractured:
        note += " (bond breaking dissipates energy, which the imbalance includes)"
    return "balance", note


class Energy(Observer):
    """``loads``: the model's loads when their work is tracked (every load acts from t = 0),
    else None; ``kind`` and ``note``: of ``measure``."""

    name = "energy"
    reserved = ("kinetic_energy", "strain_energy", "external_work")

    def __init__(self, comm, grid, kind, note, loads=None):
        self.comm, self.kind, self.note = comm, kind, note
        self.loads = loads
        self.point_volume = grid.dx * grid.dx

    @property
    def columns(self):
        names = ["kinetic_energy", "strain_energy"]
        return names + ["external_work"] if self.loads is not None else names

    def local_external_work(self, snapshot):
        """This rank's work of the loads up to t_n, J/m: sum V b . u^n."""
        b = self.loads.body_force(snapshot.t)
        u = snapshot.field("displacement")
        return float(np.vdot(b, u)) * self.point_volume

    def sample(self, snapshot):
        local = list(snapshot.local_energies())
        if self.loads is not None:
            local.append(self.local_external_work(snapshot))
        return list(parallel.total(self.comm, np.array(local)))

    def results(self, history):
        total = np.add(history.column("kinetic_energy"), history.column("strain_energy"))
        scale = float(np.abs(total).max())
        result = {"measure": self.kind, "initial": total[0], "final": total[-1],
                  "max_relative_drift": None, "reason": self.note}
        if self.kind == "drift":
            result["max_relative_drift"] = float(np.abs(total - total[0]).max() / scale) \
                if scale else 0.0
        if self.loads is not None:
            work = np.asarray(history.column("external_work"))
            result["external_work_final"] = float(work[-1])
            if self.kind == "balance":
                imbalance = np.abs(total - total[0] - work).max()
                result["max_relative_imbalance"] = float(imbalance / scale) if scale else 0.0
        return {"energy": result}

    def describe(self, results):
        e = results["energy"]
        if e["measure"] == "drift":
            return [f"energy: max relative drift {e['max_relative_drift']:.3e}"]
        if e["measure"] == "balance":
            return [f"energy balance: max |E - E(0) - W_ext| / max |E| = "
                    f"{e['max_relative_imbalance']:.3e} (W_ext = "
                    f"{e['external_work_final']:.4g} J/m at the end)"]
        return [f"energy: no drift or balance ({e['reason']})"]

    def plot(self, outdir, history):
        plots.plot_energy(os.path.join(outdir, FIGURE), history.column("time"),
                          history.column("kinetic_energy"), history.column("strain_energy"))
