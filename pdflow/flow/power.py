"""The energy of the theta step, term by term (``output.energy`` on a saturated scene).

Multiplying a step's flow rows by p_theta = theta p^{n+1} + (1 - theta) p^n and summing,

    p_theta . S (p^{n+1} - p^n) + p_theta . Q^T (u^n - u^{n-1}) + dt p_theta . H p_theta
        = dt p_theta . q,

(with the content form's jumps (S - S') p^n and (Q^T - Q'^T) u^{n-1} beside the first two
terms) gives, per unit thickness and summed over the steps,

    injection_work       dt p_theta . q            the sources' work on the fluid
    fluid_stored_energy  p_theta . S dp            at theta = 1/2 the change of p S p / 2:
                                                   the fluid's (and pores') compression
    coupling_work        p_theta . Q^T du          the work the fluid does on the skeleton
                                                   and the crack faces
    viscous_dissipation  dt p_theta . H p_theta    Darcy flow's dissipation (>= 0)
    domain_change_work   p_theta . (jumps)         the content a change of domain adds at
                                                   once (an opening made while the element
                                                   was not fracture), filled at p_theta

so that injection_work = fluid_stored_energy + coupling_work + viscous_dissipation +
domain_change_work up to the solver's tolerance, on the free rows; prescribed (drained)
rows at zero excess pressure do no work. A cavitation floor raises p after the solve: the
raise Delta makes the flow rows hold with a source A Delta (the vapour's volume, which the
ledger books lumped), whose work at p_theta is

    floor_work           p_theta . A Delta         the vapour's work on the fluid (its volume
                                                   formed at the floor's pressure)

and sits beside injection_work. Of it

    floor_mobility_work  theta dt p_theta . H Delta  what a raise made after the solve moves
                                                   through Darcy's rows (the splitting's: the
                                                   rest, p_theta . (A - theta dt H) Delta, is
                                                   the vapour's volume at p_theta)

Under the implicit coupling the system also holds K p^{n+1}
(the skeleton's volume change the step's own pressure makes): it belongs to coupling_work,
not to the stored energy.
S dp is taken as A dp / scale - theta dt H dp (A = S + theta dt H, as the solver holds it),
so flow that has released S (``FrozenThetaStep``) is accounted for too. Each rank keeps its
own partial sums (``local``).
"""

import numpy as np

TERMS = ("injection_work", "fluid_stored_energy", "coupling_work", "viscous_dissipation",
         "domain_change_work", "floor_work", "floor_mobility_work")


class FlowPower:
    """Energies of the flow steps since the start, on this rank [J per unit thickness]."""

    def __init__(self, template):
        self.local = np.zeros(len(TERMS))
        self.p_theta, self.dp, self.product = (template.duplicate() for _ in range(3))

    def record(self, step, p_new, p_old, q, divergence, jumps, vapour_source=None,
               solved=None):
        """One step of ``step`` (a ThetaStep) from p_old to p_new with its sources q (or
        None), its coupling row's Q^T du (or None), content jumps (stored, skeleton) (or
        None) and, under a floor, the vapour's source where the step solved the floor
        (``vapour_source``) or the pressure as solved before the floor raised it
        (``solved``)."""
        dt, theta = step.dt, step.theta
        p_new.copy(self.dp)
        self.dp.axpy(-1.0, p_old)
        p_old.copy(self.p_theta)
        self.p_theta.axpy(theta, self.dp)
        pt = self.p_theta.getArray(readonly=True)
        step.operator().mult(self.dp, self.product)            # scale (S + theta dt H) dp
        self.product.scale(1.0 / step.system_scale())
        stored = self.dot(pt, self.product)
        step.mobility_product(self.dp, self.product)
        stored -= theta * dt * self.dot(pt, self.product)
        step.mobility_product(self.p_theta, self.product)
        viscous = dt * self.dot(pt, self.product)
        coupling = 0.0 if divergence is None else self.dot(pt, divergence)
        if step.system_coupling(self.dp, self.product):
            stored -= self.dot(pt, self.product)
            step.system_coupling(p_new, self.product)
            coupling += self.dot(pt, self.product)
        jump = 0.0 if jumps is None else self.dot(pt, jumps[0]) + self.dot(pt, jumps[1])
        injection = 0.0 if q is None else dt * self.dot(pt, q)
        floor_work = floor_mobility = 0.0
        if vapour_source is not None:
            floor_work = self.dot(pt, vapour_source)
        elif solved is not None:
            p_new.copy(self.dp)                                # dp is spent: the raise
            self.dp.axpy(-1.0, solved)
            step.operator().mult(self.dp, self.product)
            floor_work = self.dot(pt, self.product) / step.system_scale()
            step.mobility_product(self.dp, self.product)
            floor_mobility = theta * dt * self.dot(pt, self.product)
        self.local += (injection, stored, coupling, viscous, jump, floor_work, floor_mobility)

    def dot(self, values, vec):
        """This rank's share of p_theta . vec (owned rows)."""
        return float(np.dot(values, vec.getArray(readonly=True)))

    def destroy(self):
        for vec in (self.p_theta, self.dp, self.product):
            vec.destroy()
