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

Under the implicit coupling the system also holds K p^{n+1} (the skeleton's volume change
the step's own pressure makes): it belongs to coupling_work, not to the stored energy, and
the rows are weighted by Newmark's average instead (``NewmarkPower``).
S dp is taken as A dp / scale - theta dt H dp (A = S + theta dt H, as the solver holds it),
so flow that has released S (``FrozenThetaStep``) is accounted for too. Each rank keeps its
own partial sums (``local``).
"""

import numpy as np

TERMS = ("injection_work", "fluid_stored_energy", "coupling_work", "viscous_dissipation",
         "domain_change_work", "floor_work", "floor_mobility_work")


class FlowPower:
    """Energies of the flow steps since the start, on this rank [J per unit thickness]:
    each step's rows, term by term (``rows``), weighted by its p_theta."""

    def __init__(self, template):
        self.local = np.zeros(len(TERMS))
        self.p_theta, self.dp, self.product = (template.duplicate() for _ in range(3))
        self.rows = [template.duplicate() for _ in TERMS]

    def record(self, step, p_new, p_old, q, divergence, jumps, vapour_source=None,
               solved=None):
        """One step of ``step`` (a ThetaStep) from p_old to p_new with its sources q (or
        None), its coupling row's Q^T du (or None), content jumps (stored, skeleton) (or
        None) and, under a floor, the vapour's source where the step solved the floor
        (``vapour_source``) or the pressure as solved before the floor raised it
        (``solved``)."""
        self.take_rows(step, p_new, p_old, q, divergence, jumps, vapour_source, solved)
        self.local += self.weighted(self.p_theta, self.rows)

    def take_rows(self, step, p_new, p_old, q, divergence, jumps, vapour_source, solved):
        """``rows`` = the step's row terms in TERMS' order (their sum over the terms, the
        sources' signs turned, is the step's residual); p_theta and dp by the way."""
        dt, theta = step.dt, step.theta
        injection, stored, coupling, viscous, jump, floor, floor_mobility = self.rows
        p_new.copy(self.dp)
        self.dp.axpy(-1.0, p_old)
        p_old.copy(self.p_theta)
        self.p_theta.axpy(theta, self.dp)
        step.operator().mult(self.dp, stored)                  # scale (S + theta dt H) dp
        stored.scale(1.0 / step.system_scale())
        step.mobility_product(self.dp, self.product)
        stored.axpy(-theta * dt, self.product)
        step.mobility_product(self.p_theta, viscous)
        viscous.scale(dt)
        coupling.set(0.0)
        if divergence is not None:
            coupling.axpy(1.0, divergence)
        if step.system_coupling(self.dp, self.product):
            stored.axpy(-1.0, self.product)
            step.system_coupling(p_new, self.product)
            coupling.axpy(1.0, self.product)
        jump.set(0.0)
        if jumps is not None:
            jump.axpy(1.0, jumps[0])
            jump.axpy(1.0, jumps[1])
        injection.set(0.0)
        if q is not None:
            injection.axpy(dt, q)
        floor.set(0.0)
        floor_mobility.set(0.0)
        if vapour_source is not None:
            floor.axpy(1.0, vapour_source)
        elif solved is not None:
            p_new.copy(self.dp)                                # dp is spent: the raise
            self.dp.axpy(-1.0, solved)
            step.operator().mult(self.dp, floor)
            floor.scale(1.0 / step.system_scale())
            step.mobility_product(self.dp, floor_mobility)
            floor_mobility.scale(theta * dt)

    @staticmethod
    def weighted(weight, rows):
        """This rank's share of weight . row for each row (owned rows)."""
        values = weight.getArray(readonly=True)
        return np.array([np.dot(values, row.getArray(readonly=True)) for row in rows])

    def state_vectors(self):
        """What a restart needs besides ``local``, Vecs by name (nothing: a step's account is
        its own)."""
        return {}

    def resumed(self, step_index):
        """Continue after ``state_vectors`` were read back at ``step_index``."""

    def destroy(self):
        for vec in (self.p_theta, self.dp, self.product, *self.rows):
            vec.destroy()


class NewmarkPower(FlowPower):
    """The implicit coupling's account: its momentum row takes Newmark's average p_bar^n =
    beta p^{n+1} + b p^n + c p^{n-1} (``weights``; (1/4, 1/2, 1/4) at gamma = 1/2) against
    v^n dt = (du^{n+1/2} + du^{n-1/2}) / 2, so the flow's rows n - 1 and n, averaged, are
    weighted by p_bar^n (docs/design.md): the fluid's work on the skeleton is then the
    pressure's work on the solid term by term, wherever Q stays the same over the two
    steps. The previous step's rows and p^{n-1} are kept (zero rows and p^{-1} = p^0 before
    the first step, as the solid's v^{-1/2})."""

    def __init__(self, template, weights):
        super().__init__(template)
        self.weights = weights
        self.previous_rows = [template.duplicate() for _ in TERMS]
        for row in self.previous_rows:
            row.set(0.0)
        self.p_before = template.duplicate()                  # p^{n-1}
        self.started = False

    def record(self, step, p_new, p_old, q, divergence, jumps, vapour_source=None,
               solved=None):
        self.take_rows(step, p_new, p_old, q, divergence, jumps, vapour_source, solved)
        if not self.started:
            p_old.copy(self.p_before)
            self.started = True
        weight = self.p_theta                                  # spent: p_bar^n
        beta, b, c = self.weights
        weight.set(0.0)
        weight.maxpy([beta, b, c], [p_new, p_old, self.p_before])
        self.local += 0.5 * (self.weighted(weight, self.rows) +
                             self.weighted(weight, self.previous_rows))
        self.rows, self.previous_rows = self.previous_rows, self.rows
        p_old.copy(self.p_before)

    def state_vectors(self):
        """The previous step's rows and p^{n-1}."""
        vectors = {"energy_p_before": self.p_before}
        vectors.update(("energy_row_" + name, row)
                       for name, row in zip(TERMS, self.previous_rows))
        return vectors

    def resumed(self, step_index):
        self.started = step_index > 0

    def destroy(self):
        super().destroy()
        for vec in (self.p_before, *self.previous_rows):
            vec.destroy()
