"""The theta-method pressure step of the staggered scheme (step 1 of Sect. 3.2).

Applying the theta-method to S p' + Q^T u' + H p = q (Eq. 3.1.1) gives

    (S + theta dt H) p^{n+1} = (S - (1 - theta) dt H) p^n + dt q - Q^T (u^n - u^{n-1}),

the signs of Eq. (3.4.5) corrected as in paper-notes section 2 item 6 (compression raises
p, injection raises p).  q is the nodal source vector of the step [m^2/s]; for theta < 1 a
time-dependent source should be passed as its theta-weighted value.

Prescribed pressures p = g on a set of nodes are imposed symmetrically, so that CG applies:
the system matrix A = S + theta dt H has those rows and columns replaced by the identity,
and the right-hand side is lifted accordingly.  With p^n = g on the prescribed nodes (the
step sets them first), the free rows of the right-hand side need only A and H:

    S (p^n - g) - dt H ((1 - theta) p^n + theta g) = A (p^n - g) - dt H p^n,

because p^n - g vanishes on the prescribed nodes, whose zeroed columns of A therefore do
not matter.  So S is needed only to build A, which is why flow whose coefficients never
change (``FrozenThetaStep``) lets it go once A is built.  The prescribed rows of b are g.

The system is divided by the mean diagonal of A at its first build (and after a change of
dt; kept through coefficient changes, so that an incremental update and a rebuild make the
same matrix): in SI units the entries of A are ~1e-17
(s h^2, dt k/mu_w), below the absolute zero-pivot tolerances of PETSc's factorisations
(ICC, ILU), and a scalar factor changes no CG iterate.  The prescribed rows get the
diagonal 1, so they neither dominate nor vanish in the residual.

The content form (``content_form=True``, the ``conserved`` fracture flow): the flow row is the
rate of each node's fluid content Z = S p + Q^T u, with the coefficients of the step it is
written in, so a step whose coefficients changed from S', Q' to S, Q also pays the jump

    (S - S') p^n + (Q^T - Q'^T) u^{n-1}

(``FlowMatrices.update`` with ``content``, handed to ``content_changed``) on its right-hand
side: summed over the steps, the fluid taken is the content at the end, whatever the
domains the elements passed through (docs/design.md).

The KSP (prefix ``flow_``) takes its options from PETSc's options database, where the
build step put pdflow's defaults and the scene's choices (``solver_options``).
"""

import numpy as np
from petsc4py import PETSc

from pdflow import parallel
from pdflow.errors import InstabilityError
from pdflow.flow import block_ic, cavitation, vcycle
from pdflow.flow.lag import PreconditionerLag
from pdflow.flow.multigrid import FlowMultigrid
from pdflow.flow.operator import LIBRARY, ElementBlocks, StencilOperator
from pdflow.flow.power import FlowPower
from pdflow.flow.solver_options import DEFAULTS, PREFIX, option
from pdflow.flow.volume import BalanceClosure, VolumeLedger

_REASONS = {
    getattr(PETSc.KSP.ConvergedReason, name): name
    for name in dir(PETSc.KSP.ConvergedReason)
    if name.startswith(("CONVERGED", "DIVERGED"))
}


class FlowSolveError(InstabilityError):
    """The flow KSP did not converge: the run stops with exit 3 and this diagnosis."""

    kind = "flow-solver"


class ThetaStep:
    """Advance the pressure by one theta-method step with a KSP, for coefficients that may
    change (fractured flow): the system is rebuilt when the matrices' revision changes.

    matrices          a FlowMatrices
    dt, theta         time step [s] and theta in [0, 1] (1: backward Euler, 0.5: Crank-Nicolson)
    dirichlet_rows    global indices of owned nodes with prescribed pressure
    dirichlet_values  their pressures [Pa], scalar or one per row
    floor             a cavitation floor [Pa] the pressure cannot fall below: the volume it
                      takes is vapour (``vapour``, ``_cavitate``); None: no floor
    content_form      the flow row is the rate of the fluid content (module docstring):
                      ``content_stored`` and ``content_skeleton`` receive a coefficient
                      change's jumps, and ``content_changed`` says they hold one
    """

    def __init__(self, matrices, dt, theta=0.5, dirichlet_rows=(), dirichlet_values=0.0,
                 floor=None, content_form=False, cavitation_solve="split"):
        self._prepare(matrices, dt, theta, dirichlet_rows, dirichlet_values, floor,
                      cavitation_solve)
        if content_form:
            self.content_stored = matrices.S.createVecLeft()
            self.content_skeleton = matrices.S.createVecLeft()
        self._assemble_system()
        self.ledger.read(matrices.S, matrices.H)
        self._read_stencil()
        self.ksp = self._create_ksp()

    def _prepare(self, matrices, dt, theta, dirichlet_rows, dirichlet_values, floor,
                 cavitation_solve="split"):
        """Work vectors, the prescribed rows, and the operators the options ask for."""
        self.matrices, self.theta = matrices, float(theta)
        self.floor = floor
        # the floor solved in the step (cavitation.Complementarity) or projected after it
        self.complementarity = cavitation.Complementarity(self) \
            if floor is not None and cavitation_solve == "complementarity" else None
        # vapour volume of each owned node under a floor [m^2]
        self.vapour = None if floor is None else np.zeros(matrices.S.getLocalSize()[0])
        self.dt = float(dt)
        S = matrices.S
        self.A = S.duplicate(copy=False)
        self.pattern_revision = 0            # up when A is made anew in another pattern
        # S and H share the Q1 pattern; keep it through zeroRowsColumns so that the next
        # rebuild is a copy of values.
        self.A.setOption(PETSc.Mat.Option.KEEP_NONZERO_PATTERN, True)
        self._rhs, self._work = S.createVecLeft(), S.createVecLeft()
        # p^{n-1}, for the initial guess 2 p^n - p^{n-1} (``remember`` sets it to p^0)
        self.p_previous = S.createVecLeft()
        self._du = matrices.da_u.createGlobalVec()
        self._rows = np.asarray(dirichlet_rows, dtype=PETSc.IntType)
        # the same rows as positions in this rank's part of a Vec
        self._local_rows = self._rows - self._rhs.getOwnershipRange()[0]
        # every rank's prescribed rows, which elements on this rank may touch
        self._prescribed = np.concatenate(
            parallel.gathered(S.getComm().tompi4py(), self._rows)).astype(PETSc.IntType)
        self.incremental = option("incremental_update", DEFAULTS["incremental_update"])
        self.set_dirichlet_values(dirichlet_values)
        self.ledger = VolumeLedger(self._rows, self._local_rows, theta)
        # CG multiplies by the stencil read out of A (cheaper than the AIJ product) when it
        # is compiled; A stays the preconditioner's matrix.
        self.stencil = self.h_stencil = None
        runs = option("stencil_regular_runs", DEFAULTS["stencil_regular_runs"])
        if LIBRARY is not None and option("stencil_operator", DEFAULTS["stencil_operator"]):
            self.stencil = StencilOperator(matrices.da_p, regular_runs=runs)
        # decided before the PC is made: a PC made "mg" and then switched would keep PCMG's
        # use of the operator (a shell) for the factorisation of block Jacobi
        self.pc_type = option("pc_type", DEFAULTS["pc_type"])
        self.lag = PreconditionerLag(option("pc_lag", DEFAULTS["pc_lag"]), self.pc_type)
        self.multigrid = self.vcycle = self.block_ic = None
        if self.pc_type == "mg":
            self.multigrid = FlowMultigrid(
                matrices.da_p, self._mg_stencil_min_nodes(),
                option("mg_coarse_max_nodes", DEFAULTS["mg_coarse_max_nodes"]), runs)
        self._built_revision = self._scale = None
        self.content_stored = self.content_skeleton = None
        self._jump_pending = False
        self.iterations, self.total_iterations, self.reason = 0, 0, None
        self.solves, self.max_iterations = 0, 0
        self.power = self._divergence = self._floor_record = None
        # (the rows, not a bound method: a reference cycle would outlive PETSc at exit)
        self.closure = BalanceClosure(self._local_rows)

    def _create_ksp(self):
        ksp = PETSc.KSP().create(comm=self.A.getComm())
        ksp.setOptionsPrefix(PREFIX)
        ksp.setOperators(self.operator(), self.A)
        ksp.getPC().setType(self.pc_type)
        if block_ic.compiled(self.pc_type):
            self.block_ic = block_ic.install(ksp.getPC())
        # the step passes 2 p^n - p^{n-1} as the first guess for p^{n+1}
        ksp.setInitialGuessNonzero(True)
        fused = self.multigrid is not None and vcycle.fusable(self.multigrid, self.stencil)
        if self.multigrid is not None:
            if not fused:
                # PCMG needs its interpolations before setFromOptions reads the level options
                self.multigrid.configure(ksp.getPC())
            self.multigrid.update(self.A)
        if fused:
            self.vcycle = vcycle.install(ksp.getPC(), self.multigrid, self.stencil)
        ksp.setFromOptions()
        return ksp

    def track_power(self):
        """Account the step's energies from now on (output.energy)."""
        self.power = self._power_account()
        self._divergence = self._rhs.duplicate()
        # the floor's vapour source or the pressure before its raise, for the account
        self._floor_record = self._rhs.duplicate() if self.floor is not None else None

    def _power_account(self):
        """The step's rows weighted by p_theta (``FlowPower``)."""
        return FlowPower(self._rhs)

    def system_scale(self):
        """The factor the system matrix A = S + theta dt H is held multiplied by."""
        return self._scale

    def content_changed(self):
        """``content_stored`` and ``content_skeleton`` hold the jump of a coefficient change
        (FlowMatrices.update's ``content``): the next step pays it, and the ledger books it."""
        self.ledger.record_content_change(self.content_stored, self.content_skeleton)
        self._jump_pending = True

    def set_dirichlet_values(self, values):
        """Set the prescribed pressures g on the rows given at construction."""
        self._g = np.array(np.broadcast_to(np.asarray(values, dtype=float), self._rows.shape))

    def remember(self, p):
        """Take p as the state before the first step (p^{-1} = p^0: the first guess is p^0)."""
        p.copy(self.p_previous)

    def _extrapolate(self, p):
        """p = 2 p^n - p^{n-1}, the first guess for p^{n+1} (exact for a pressure linear in
        time), and p^{n-1} = p^n for the next step. The prescribed rows stay g."""
        p.copy(self._work)
        p.scale(2.0)
        p.axpy(-1.0, self.p_previous)
        self._work.copy(self.p_previous)

    def _set_prescribed(self, vec, values):
        """vec = values on the prescribed rows: owned rows, written in place, no collective
        (``with`` marks the Vec changed, so no stale cached norm survives)."""
        with vec as array:
            array[self._local_rows] = values

    def rebuild_next(self):
        """Build the system from the matrices at the next step, not by an update."""
        self._built_revision = None

    def _mg_stencil_min_nodes(self):
        """Nodes a rank from which a coarse level smooths with its 9-point stencil."""
        return option("mg_stencil_min_nodes", DEFAULTS["mg_stencil_min_nodes"])

    def set_timestep(self, dt):
        """Change dt; the system matrix is rebuilt at the next step."""
        if float(dt) != self.dt:
            self.dt, self._built_revision, self._scale = float(dt), None, None
            self.lag.renew_next()                  # the scale changed

    def _build_system(self):
        """A from the current coefficients, and what is read out of it: the stencil
        weights and the multigrid's coarse operators. After one update since the last build
        (a fractured run's every step) only its change is applied (``_apply_change``)."""
        change = self.matrices.change
        if self.incremental and self._built_revision is not None and change is not None \
                and change.revision == self._built_revision + 1:
            prescribed_changed = self._apply_change()
        else:
            self._assemble_system()
            self._read_stencil()
            if self.multigrid is not None:
                self.multigrid.update(self.A)
            prescribed_changed = True
        self.ledger.read(self.matrices.S, self.matrices.H, prescribed_changed)

    def _apply_change(self):
        """The last update's element changes scale (dS + theta dt dH), prescribed rows and
        columns left at the identity, added into A, its stencil and the coarse operators:
        the rebuilt system to rounding, at the cost of the changed elements. Returns
        whether the change touched a prescribed row on any rank."""
        m = self.matrices
        rows, cols, values = m.change_blocks(self.theta * self.dt)
        prescribed = np.isin(rows, self._prescribed)
        keep_rows = (rows >= 0) & ~prescribed
        keep_cols = ~np.isin(cols, self._prescribed)
        values = self._scale * values * keep_rows[:, :, None] * keep_cols[:, None, :]
        if len(values):      # (petsc4py divides by the number of rows)
            self.A.setValuesRCV(np.where(keep_rows, rows, -1), np.where(keep_cols, cols, -1),
                                values.reshape(len(values), 16),
                                addv=PETSc.InsertMode.ADD_VALUES)
        self.A.assemble()
        comm = m.da_p.getComm().tompi4py()
        prescribed_changed = parallel.anywhere(comm, bool(prescribed.any()))
        self._built_revision = m.revision
        if self.stencil is None and self.multigrid is None:
            return prescribed_changed
        natural = m.da_p.getAO().petsc2app(cols.astype(PETSc.IntType).ravel())
        nx = m.da_p.getSizes()[0]
        # every rank's change: a crack's few elements, cheaper to share than to reduce
        # whole weight planes onto their owners
        parts = parallel.gathered(comm, ((natural % nx).reshape(cols.shape),
                                         (natural // nx).reshape(cols.shape), values))
        blocks = ElementBlocks(*(np.concatenate(arrays) for arrays in zip(*parts)))
        if self.stencil is not None:
            self.stencil.add(blocks)
        if self.multigrid is not None:
            self.multigrid.add(blocks)
        return prescribed_changed

    def _read_stencil(self):
        if self.stencil is not None:
            self.stencil.read(self.A)

    def _assemble_system(self):
        """A = (S + theta dt H) / mean diagonal, prescribed rows and columns set to I."""
        self._sum_system()
        if self._scale is None:
            diagonal = self.A.getDiagonal(self._work)
            self._scale = diagonal.getSize() / diagonal.sum()
        self.A.scale(self._scale)
        self.A.zeroRowsColumns(self._rows, diag=1.0)
        self.A.setOption(PETSc.Mat.Option.SYMMETRIC, True)
        self._built_revision = self.matrices.revision

    def _sum_system(self):
        """A = S + theta dt H, unscaled."""
        m = self.matrices
        same = PETSc.Mat.Structure.SAME_NONZERO_PATTERN
        m.S.copy(self.A, structure=same)
        self.A.axpy(self.theta * self.dt, m.H, structure=same)

    def operator(self):
        """The system matrix as the solver applies it: the stencil shell or A."""
        return self.A if self.stencil is None else self.stencil.as_matrix()

    def mobility_product(self, p, out):
        """out = H p."""
        self.matrices.H.mult(p, out)

    def step(self, p, q=None, u_now=None, u_prev=None, skeleton=None):
        """Overwrite p = p^n with p^{n+1} (its prescribed nodes are set to g first); q: nodal
        sources [m^2/s] or None; u_now, u_prev: u^n and u^{n-1} on da_u, or None for no
        coupling; ``skeleton``: the coupling row's volume change over the step given
        instead of Q^T (u^n - u^{n-1}) (a vector on da_p).  Returns the KSP iterations."""
        if self._built_revision != self.matrices.revision:
            self._build_system()
        m, rhs, work, dt = self.matrices, self._rhs, self._work, self.dt
        self._set_prescribed(p, self._g)                   # p^n = g on the prescribed nodes
        p.copy(work)
        self._set_prescribed(work, 0.0)                    # p^n - g
        self.operator().mult(work, rhs)                    # scale A (p^n - g)
        self._lift(work, rhs)
        self.mobility_product(p, work)
        rhs.axpy(-dt * self._scale, work)
        if q is not None:
            rhs.axpy(dt * self._scale, q)
        if skeleton is not None:
            skeleton.copy(work)
        elif u_now is not None:
            u_now.copy(self._du)
            self._du.axpy(-1.0, u_prev)
            m.divergence(self._du, work)
        coupled = skeleton is not None or u_now is not None
        if coupled:
            rhs.axpy(-self._scale, work)
        jumps = None
        if self._jump_pending:
            rhs.axpy(-self._scale, self.content_stored)
            rhs.axpy(-self._scale, self.content_skeleton)
            self._jump_pending = False
            jumps = (self.content_stored, self.content_skeleton)
        self.ledger.record_rhs(dt, work if coupled else None, q)
        if self.power is not None and coupled:
            work.copy(self._divergence)
        self._set_prescribed(rhs, self._g)
        self._extrapolate(p)
        floor = {}                      # what the energy account needs of the floor
        if self.complementarity is not None:
            change = self.complementarity.solve(p, rhs, self._solve_plain)
            self.ledger.record_cavitation(change)
            if self.power is not None:
                with self._floor_record as values:
                    values[:] = change
                floor = {"vapour_source": self._floor_record}
        else:
            self._solve_plain(rhs, p)
            if self.floor is not None:
                if self.power is not None:
                    p.copy(self._floor_record)
                    floor = {"solved": self._floor_record}
                self._cavitate(p)
        self._solved(p)
        if self.power is not None:
            self.power.record(self, p, self.p_previous, q,
                              self._divergence if coupled else None, jumps, **floor)
        self.ledger.record_pressure(dt, p, self.p_previous, self._work)
        return self.iterations

    def _solve_plain(self, rhs, p):
        """The step's system solved for p (its first guess on entry), the balance closed."""
        renew = self.lag.renew(self.iterations)
        self.ksp.getPC().setReusePreconditioner(not renew)
        self.ksp.solve(rhs, p)
        self._check_convergence()
        self.lag.solved(renew, self.iterations)
        self.closure.close(p, rhs, self.operator(), (self.matrices.revision, self.dt))

    def local_prescribed_rows(self):
        """The prescribed rows as positions in this rank's part of a Vec."""
        return self._local_rows

    def _lift(self, p_minus_g, rhs):
        """Take from rhs what the system matrix holds beyond S + theta dt H, applied to
        p^n - g (nothing here; ``ImplicitCouplingStep``)."""

    def system_coupling(self, p, out):
        """out = the skeleton's volume change the system matrix holds for a pressure p, if
        it holds one (False here; ``ImplicitCouplingStep``: K p)."""
        return False

    def _solved(self, p):
        """Book what the step's final pressure moves beyond S and H before the ledger reads
        the step's pressures (nothing here; ``ImplicitCouplingStep``)."""

    def _floor_storage(self):
        """Each node's volume per unit pressure that the floor's raise takes (S 1)."""
        return self.ledger.row_sums.getArray(readonly=True)

    def _cavitate(self, p):
        """The floor as vapour after the solve (``cavitation.project``): a lag is an empty
        crack, filled with liquid only as its vapour goes."""
        with p as values:
            change = cavitation.project(values, self.floor, self.vapour, self._floor_storage())
        self.ledger.record_cavitation(change)

    def _check_convergence(self):
        reason = self.ksp.getConvergedReason()
        self.iterations = self.ksp.getIterationNumber()
        self.total_iterations += self.iterations
        self.solves += 1
        self.max_iterations = max(self.max_iterations, self.iterations)
        self.reason = _REASONS.get(reason, str(reason))
        if reason < 0:
            raise FlowSolveError(
                f"flow KSP ({self.ksp.getType()}/{self.pc_name()}) failed: "
                f"{self.reason} after {self.iterations} iterations, residual norm "
                f"{self.ksp.getResidualNorm():.3e}",
                facts={"reason": self.reason, "iterations": self.iterations})

    def pc_name(self):
        """The preconditioner's PETSc name (of what the fused cycle and the compiled blocks,
        Python PCs, compute)."""
        if self.vcycle is not None:
            return "mg"
        return "bjacobi" if self.block_ic is not None else self.ksp.getPC().getType()

    def destroy(self):
        self.ksp.destroy()
        if self.complementarity is not None:
            self.complementarity.destroy()
        for python_pc in (self.vcycle, self.block_ic):
            if python_pc is not None:
                python_pc.release()
        for stencil in (self.h_stencil, self.stencil):   # the sharing one first
            if stencil is not None:
                stencil.destroy()
        if self.A is not None:
            self.A.destroy()
        if self.multigrid is not None:
            self.multigrid.destroy()
        for v in (self._rhs, self._work, self._du, self.p_previous, self.content_stored,
                  self.content_skeleton, self._divergence, self._floor_record):
            if v is not None:
                v.destroy()
        if self.power is not None:
            self.power.destroy()
        self.ledger.destroy()
        self.closure.destroy()
