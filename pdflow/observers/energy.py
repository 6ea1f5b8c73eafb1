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
from pdflow.explicit import SOLID_POWER_TERMS
from pdflow.flow.power import TERMS as FLOW_POWER_TERMS
from pdflow.observers.base import Observer


FIGURE = "energy.png"


def measure(loaded, saturated, fluid_driven, loads_from_start, fractured, damped=False,
            coupling="fe"):
    """(what the energy result measures: "drift", "balance", "coupled" or None, the note
    saying how or why not)."""
    if saturated and coupling == "fe":
        note = ("coupled: the loads' and the sources' work against the solid's kinetic and "
                "strain energy, damping, Darcy flow's dissipation, the fluid's stored energy "
                "and, with fracture, G_c per unit of new crack; residual_over_work = "
                "residual / (injection_work + load_work) at the end")
        return "coupled", note
    if saturated:
        return None, (f"flow.coupling = {coupling}: the pressure's force is inside the PD "
                      "force (Eq. 2.14), so its work on the solid is not separated")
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
    else None; ``kind`` and ``note``: of ``measure``; ``powers``: the solid's and the flow's
    power accounts of a coupled run (``SolidPower``, ``FlowPower``), with ``G_c`` for the
    fracture energy of its new crack (None: no fracture)."""

    name = "energy"
    reserved = ("kinetic_energy", "strain_energy", "external_work") + SOLID_POWER_TERMS + \
        FLOW_POWER_TERMS

    def __init__(self, comm, grid, kind, note, loads=None, powers=None, G_c=None):
        self.comm, self.kind, self.note = comm, kind, note
        self.loads = loads
        self.point_volume = grid.dx * grid.dx
        self.powers, self.G_c = powers, G_c

    @property
    def columns(self):
        names = ["kinetic_energy", "strain_energy"]
        if self.loads is not None:
            names.append("external_work")
        if self.powers is not None:
            names += list(SOLID_POWER_TERMS) + list(FLOW_POWER_TERMS)
        return names

    def local_external_work(self, snapshot):
        """This rank's work of the loads up to t_n, J/m: sum V b . u^n."""
        b = self.loads.body_force(snapshot.t)
        u = snapshot.field("displacement")
        return float(np.vdot(b, u)) * self.point_volume

    def sample(self, snapshot):
        local = list(snapshot.local_energies())
        if self.loads is not None:
            local.append(self.local_external_work(snapshot))
        if self.powers is not None:
            local += [*self.powers[0].local, *self.powers[1].local]
        return list(parallel.total(self.comm, np.array(local)))

    def state(self):
        """Every rank's partial sums (collective: the checkpoint's attribute is the same on
        all ranks, as parallel HDF5 needs)."""
        if self.powers is None:
            return None
        local = [*self.powers[0].local.tolist(), *self.powers[1].local.tolist()]
        return {"ranks": parallel.gathered(self.comm, local)}

    def restore(self, state):
        """Each rank its own sums at the writer's size; at another size rank 0 takes their
        total (the sums are added over the ranks at each sample)."""
        if self.powers is None or state is None:
            return
        ranks = np.array(state["ranks"], dtype=float)
        if len(ranks) == self.comm.size:
            mine = ranks[self.comm.rank]
        else:
            mine = ranks.sum(axis=0) if self.comm.rank == 0 else np.zeros(ranks.shape[1])
        solid = len(self.powers[0].local)
        self.powers[0].local[:] = mine[:solid]
        self.powers[1].local[:] = mine[solid:]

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
        if self.kind == "coupled":
            result["coupled"] = self.coupled_balance(history, total)
        return {"energy": result}

    def coupled_balance(self, history, total):
        """The terms at the end [J/m] and the three balances: the fluid's (sources' work =
        stored + coupling + viscous), the coupling's (the fluid's work on the skeleton
        against the pressure's work on the solid: the staggering's), and the whole run's
        (sources', loads' and the floor's work = mechanical energy + damping + viscous + stored +
        G_c x new crack + the domain changes' filling); the solid's own residual is what
        breaking bonds took."""
        final = {name: float(history.column(name)[-1])
                 for name in SOLID_POWER_TERMS + FLOW_POWER_TERMS}
        final["mechanical_energy_change"] = float(total[-1] - total[0])
        advance = None
        if self.G_c is not None and "crack_length" in history.columns:
            lengths = history.column("crack_length")
            advance = float(lengths[-1] - lengths[0])
        final["fracture_energy"] = 0.0 if advance is None else self.G_c * advance
        work = final["injection_work"] + final["load_work"] + final["floor_work"]
        taken = final["mechanical_energy_change"] + final["damping_dissipation"] + \
            final["viscous_dissipation"] + final["fluid_stored_energy"] + \
            final["fracture_energy"] + final["domain_change_work"]
        breaking = final["load_work"] + final["pressure_work"] - \
            final["mechanical_energy_change"] - final["damping_dissipation"]

        def share(value):
            return value / work if work else None
        return {"final": final, "residual": work - taken, "residual_over_work": share(work - taken),
                "fluid_residual_over_work": share(final["injection_work"] +
                                                  final["floor_work"] -
                                                  final["fluid_stored_energy"] -
                                                  final["coupling_work"] -
                                                  final["viscous_dissipation"] -
                                                  final["domain_change_work"]),
                "domain_change_over_work": share(final["domain_change_work"]),
                "floor_over_work": share(final["floor_work"]),
                "floor_mobility_over_work": share(final["floor_mobility_work"]),
                "coupling_mismatch_over_work": share(final["coupling_work"] -
                                                     final["pressure_work"]),
                "breaking_energy": breaking, "crack_advance": advance,
                "breaking_over_G_c_advance": breaking / final["fracture_energy"]
                if final["fracture_energy"] else None}

    def describe(self, results):
        e = results["energy"]
        if e["measure"] == "drift":
            return [f"energy: max relative drift {e['max_relative_drift']:.3e}"]
        if e["measure"] == "balance":
            return [f"energy balance: max |E - E(0) - W_ext| / max |E| = "
                    f"{e['max_relative_imbalance']:.3e} (W_ext = "
                    f"{e['external_work_final']:.4g} J/m at the end)"]
        if e["measure"] == "coupled":
            c = e["coupled"]
            text = "n/a" if c["residual_over_work"] is None else f"{c['residual_over_work']:.3e}"
            return [f"energy: residual / work {text} (sources' work "
                    f"{c['final']['injection_work']:.4g} J/m, loads' "
                    f"{c['final']['load_work']:.4g} J/m, viscous "
                    f"{c['final']['viscous_dissipation']:.4g}, fracture "
                    f"{c['final']['fracture_energy']:.4g})"]
        return [f"energy: no drift or balance ({e['reason']})"]

    def plot(self, outdir, history):
        plots.plot_energy(os.path.join(outdir, FIGURE), history.column("time"),
                          history.column("kinetic_energy"), history.column("strain_energy"))
