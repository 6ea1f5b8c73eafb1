"""The theta step with the coupling implicit (``flow.coupling_step: implicit``): the pressure
solved with the solid's increment of the same step, so that the explicit step faces the
drained solid only (docs/design.md, "The coupling implicit in the pressure step")."""

import numpy as np
from petsc4py import PETSc

from pdflow.flow.power import NewmarkPower
from pdflow.flow.theta import ThetaStep


def newmark_weights(gamma=0.5):
    """(beta, b, c) of the momentum row's pressure beta p^{n+1} + b p^n + c p^{n-1}: Newmark's
    three-level average with beta = (gamma + 1/2)^2 / 4, b = 1/2 - 2 beta + gamma,
    c = 1/2 + beta - gamma (docs/design.md): gamma = 1/2 the trapezoidal (1/4, 1/2, 1/4),
    no numerical damping; above it the unresolved undrained modes decay by sqrt(c / beta) a
    step and the pressure's force lags by (gamma - 1/2) dt; 3/2 is p^{n+1} alone."""
    beta = 0.25 * (gamma + 0.5) ** 2
    return beta, 0.5 - 2.0 * beta + gamma, 0.5 + beta - gamma


class ImplicitCouplingStep(ThetaStep):
    """The theta step with the coupling implicit (``flow.coupling_step: implicit``,
    docs/design.md): the solid's displacement at the step's end is u^{n+1} = u* + C Q p^{n+1},
    u* its prediction with the pressure's force of the known part of Newmark's average
    (p^{n+1} + 2 p^n + p^{n-1}) / 4, C = dt^2 / (4 (1 + c dt / 2) rho dx^2) (``factor``), so
    the flow row's increment Q^T (u^{n+1} - u^n) makes the system

        (S + theta dt H + C Q^T Q) p^{n+1} = (S - (1 - theta) dt H) p^n + dt q - Q^T (u* - u^n)

    and the step passes u* and u^n where the staggered one passes u^n and u^{n-1}. K = C Q^T Q
    (the momentum row's Q, with the crack's alpha_f) has a 5 x 5 stencil where a Biot
    coefficient is not zero: the system is an AIJ matrix of the union of the Q1 pattern and
    K's, without the 9-point stencil operator (so a rock of alpha = 0, as in ``kgd``, keeps
    its 9-point rows), and K is formed again, with A's pattern, only when a Biot coefficient
    changed (a change of domain); the incremental update adds the storage and mobility
    changes into A as in ``ThetaStep``."""

    def __init__(self, matrices, dt, theta=0.5, dirichlet_rows=(), dirichlet_values=0.0,
                 floor=None, content_form=False, factor=None, cavitation_solve="split",
                 weights=newmark_weights()):
        if matrices.Qt is None:
            raise ValueError("the implicit coupling needs the assembled coupling "
                             "(FlowMatrices(assembled_coupling=True))")
        self.factor = float(factor)
        self.weights = tuple(float(w) for w in weights)      # newmark_weights
        self.K = self._k_revision = None
        self._k_stale = False
        self._k_row_sums = self._k_row_sums_revision = None
        super().__init__(matrices, dt, theta, dirichlet_rows, dirichlet_values, floor,
                         content_form, cavitation_solve)

    def _prepare(self, *args):
        super()._prepare(*args)
        self.stencil = None
        self._k_work = self._rhs.duplicate()

    def _power_account(self):
        return NewmarkPower(self._rhs, self.weights)

    def _mg_stencil_min_nodes(self):
        """Never: the multigrid's levels keep AIJ (P^T A P of a 25-point A is 25-point)."""
        return np.inf

    def _build_system(self):
        self._k_stale = self._k_revision != self.matrices.coupling_revision
        if self._k_stale:
            self._built_revision = None                  # a full build, K with it
            if self.multigrid is not None:
                self.multigrid.forget_operators()        # A's pattern follows K's
        super()._build_system()
        if self._k_stale:
            self.ksp.setOperators(self.A, self.A)
            self.lag.renew_next()                        # a new pattern: a new factor
        self._k_stale = False

    def _form_coupling(self):
        """K = C Qt Qm^T (Qm: the momentum row's coupling, Qt where it has none)."""
        m = self.matrices
        if self.K is not None:
            # formed anew: PETSc 3.18's parallel A B^T fails to reuse its product
            self.K.destroy()
        self.K = m.coupling_nonzero().matTransposeMult(m.coupling_nonzero(m.Qm is not None))
        self.K.scale(self.factor)
        self._k_revision = m.coupling_revision

    def _sum_system(self):
        """A = S + theta dt H + K, unscaled, in the union of their patterns."""
        m = self.matrices
        if self.K is None or self._k_stale:
            self._form_coupling()
            self._take_pattern()
        subset = PETSc.Mat.Structure.SUBSET_NONZERO_PATTERN
        self.A.zeroEntries()
        self.A.axpy(1.0, self.K, structure=subset)
        self.A.axpy(1.0, m.S, structure=subset)
        self.A.axpy(self.theta * self.dt, m.H, structure=subset)

    def _take_pattern(self):
        """A made anew in the union of the Q1 pattern (S, H) and K's."""
        A = self.matrices.S.duplicate(copy=False)
        A.axpy(1.0, self.K, structure=PETSc.Mat.Structure.DIFFERENT_NONZERO_PATTERN)
        A.setOption(PETSc.Mat.Option.KEEP_NONZERO_PATTERN, True)
        self.A.destroy()
        self.A = A
        self.pattern_revision += 1
        if self.block_ic is not None:
            self.block_ic.forget_pattern()

    def _lift(self, p_minus_g, rhs):
        self.K.mult(p_minus_g, self._k_work)
        rhs.axpy(-self._scale, self._k_work)

    def system_coupling(self, p, out):
        self.K.mult(p, out)
        return True

    def _solved(self, p):
        """K p^{n+1}, the skeleton's volume change the pressure makes, into the ledger (of
        the final pressure, the floor's raise included: the solid moves by C Q of it)."""
        self.K.mult(p, self._k_work)
        self.ledger.record_skeleton(self._k_work)

    def _floor_storage(self):
        """S 1 + K^T 1: a raise of the pressure at a node after the solve also opens the
        solid by K of it in the same step (u^{n+1} = u* + C Q p^{n+1}), a volume the vapour
        fills too; summed over the nodes the ledger's stored, skeleton (1^T K r) and
        cavitated terms then close (K^T 1 = K 1 where Qm = Qt)."""
        if self._k_row_sums_revision != self._k_revision:
            ones = self._k_work.duplicate()
            ones.set(1.0)
            self.K.multTranspose(ones, self._k_work)
            ones.destroy()
            self._k_row_sums = self._k_work.getArray(readonly=True).copy()
            self._k_row_sums_revision = self._k_revision
        return super()._floor_storage() + self._k_row_sums

    def destroy(self):
        super().destroy()
        for obj in (self.K, self._k_work):
            if obj is not None:
                obj.destroy()
