"""The theta-method pressure step of the staggered scheme (step 1 of Sect. 3.2).

Applying the theta-method to S p' + Q^T u' + H p = q (Eq. 3.1.1) gives

    (S + theta dt H) p^{n+1} = (S - (1 - theta) dt H) p^n + dt q - Q^T (u^n - u^{n-1}),

the signs of Eq. (3.4.5) corrected as in paper-notes section 2 item 6 (compression raises
p, injection raises p).  q is the nodal source vector of the step [m^2/s]; for theta < 1 a
time-dependent source should be passed as its theta-weighted value.

Prescribed pressures p = g on a set of nodes are imposed symmetrically, so that CG applies:
the system matrix A = S + theta dt H has those rows and columns replaced by the identity,
and the right-hand side is lifted by A g, which can be folded into the two products the
step needs anyway:

    b = S (p^n - g) - dt H ((1 - theta) p^n + theta g) + dt q - Q^T (u^n - u^{n-1}),
    b = g on the prescribed nodes,

because g is zero off them.  The system is divided by the mean diagonal of A: in SI units
the entries of A are ~1e-17 (s h^2, dt k/mu_w), below the absolute zero-pivot tolerances
of PETSc's factorisations (ICC, ILU), and a scalar factor changes no CG iterate.  The
prescribed rows get the diagonal 1, so they neither dominate nor vanish in the residual.
"""

import numpy as np
from petsc4py import PETSc

from pdflow.errors import InstabilityError

# Measured on the 400 x 160 forerunning grid (dt = 1e-7 s, theta = 0.5, one rank): CG with
# block Jacobi / ICC(0) took 20 iterations and 22 ms a step, 26 ms when the coefficients had
# changed; Jacobi 64 iterations, 36 ms; GAMG 10 iterations, 44 ms, 61 ms after a change.
KSP_DEFAULTS = {"ksp_type": "cg", "pc_type": "bjacobi", "sub_pc_type": "icc",
                "rtol": 1e-10, "max_it": 10000}

_REASONS = {
    getattr(PETSc.KSP.ConvergedReason, name): name
    for name in dir(PETSc.KSP.ConvergedReason)
    if name.startswith(("CONVERGED", "DIVERGED"))
}


class FlowSolveError(InstabilityError):
    """The flow KSP did not converge: the run stops with exit 3 and this diagnosis."""


class ThetaStep:
    """Advance the pressure by one theta-method step with a KSP (options prefix ``flow_``).

    matrices          a FlowMatrices; the system is rebuilt when its revision changes
    dt, theta         time step [s] and theta in [0, 1] (1: backward Euler, 0.5: Crank-Nicolson)
    dirichlet_rows    global indices of owned nodes with prescribed pressure
    dirichlet_values  their pressures [Pa], scalar or one per row
    """

    def __init__(self, matrices, dt, theta=0.5, dirichlet_rows=(), dirichlet_values=0.0):
        self.matrices, self.theta = matrices, float(theta)
        self.dt = float(dt)
        S = matrices.S
        self.A = S.duplicate(copy=False)
        # S and H share the Q1 pattern; keep it through zeroRowsColumns so that the next
        # rebuild is a copy of values.
        self.A.setOption(PETSc.Mat.Option.KEEP_NONZERO_PATTERN, True)
        self._rhs, self._work, self._flux = S.createVecLeft(), S.createVecLeft(), S.createVecLeft()
        self._prescribed = S.createVecLeft()
        self._free = S.createVecLeft()
        self._du = matrices.Qt.createVecRight()
        self._rows = np.asarray(dirichlet_rows, dtype=PETSc.IntType)
        self._free.set(1.0)
        self._free.setValues(self._rows, np.zeros(self._rows.size))
        self._free.assemble()
        self.set_dirichlet_values(dirichlet_values)
        self._built_revision = None
        self.ksp = self._create_ksp()
        self.iterations, self.total_iterations, self.reason = 0, 0, None

    def _create_ksp(self):
        ksp = PETSc.KSP().create(comm=self.A.getComm())
        ksp.setOptionsPrefix("flow_")
        ksp.setOperators(self.A)
        ksp.setType(KSP_DEFAULTS["ksp_type"])
        ksp.getPC().setType(KSP_DEFAULTS["pc_type"])
        ksp.setTolerances(rtol=KSP_DEFAULTS["rtol"], max_it=KSP_DEFAULTS["max_it"])
        # p^n is a good first guess for p^{n+1}.
        ksp.setInitialGuessNonzero(True)
        ksp.setFromOptions()
        if ksp.getPC().getType() == "bjacobi":
            # The blocks' KSPs exist only after setup and read flow_sub_ options then, so
            # the default goes into the options database where a command line wins.
            sub_options = PETSc.Options("flow_sub_")
            if not sub_options.hasName("pc_type"):
                sub_options["pc_type"] = KSP_DEFAULTS["sub_pc_type"]
        return ksp

    def set_dirichlet_values(self, values):
        """Set the prescribed pressures g on the rows given at construction (collective)."""
        self._prescribed.zeroEntries()
        values = np.broadcast_to(np.asarray(values, dtype=float), self._rows.shape)
        self._prescribed.setValues(self._rows, values)
        self._prescribed.assemble()

    def set_timestep(self, dt):
        """Change dt; the system matrix is rebuilt at the next step."""
        if float(dt) != self.dt:
            self.dt, self._built_revision = float(dt), None

    def _build_system(self):
        """A = (S + theta dt H) / mean diagonal, prescribed rows and columns set to I."""
        m = self.matrices
        same = PETSc.Mat.Structure.SAME_NONZERO_PATTERN
        m.S.copy(self.A, structure=same)
        self.A.axpy(self.theta * self.dt, m.H, structure=same)
        diagonal = self.A.getDiagonal(self._work)
        self._scale = diagonal.getSize() / diagonal.sum()
        self.A.scale(self._scale)
        self.A.zeroRowsColumns(self._rows, diag=1.0)
        self.A.setOption(PETSc.Mat.Option.SYMMETRIC, True)
        self._built_revision = m.revision

    def step(self, p, q=None, u_now=None, u_prev=None):
        """Overwrite p = p^n with p^{n+1}; q: nodal sources [m^2/s] or None; u_now, u_prev:
        u^n and u^{n-1} on da_u, or None for no coupling.  Returns the KSP iterations."""
        if self._built_revision != self.matrices.revision:
            self._build_system()
        m, rhs, work, dt, theta = self.matrices, self._rhs, self._work, self.dt, self.theta
        p.copy(work)
        work.axpy(-1.0, self._prescribed)
        m.S.mult(work, rhs)
        work.axpby(1.0, 1.0 - theta, self._prescribed)   # (1 - theta) p^n + theta g
        m.H.mult(work, self._flux)
        rhs.axpy(-dt, self._flux)
        if q is not None:
            rhs.axpy(dt, q)
        if u_now is not None:
            u_now.copy(self._du)
            self._du.axpy(-1.0, u_prev)
            m.Qt.mult(self._du, work)
            rhs.axpy(-1.0, work)
        rhs.pointwiseMult(rhs, self._free)
        rhs.axpby(1.0, self._scale, self._prescribed)
        p.pointwiseMult(p, self._free)
        p.axpy(1.0, self._prescribed)
        self.ksp.solve(rhs, p)
        self._check_convergence()
        return self.iterations

    def _check_convergence(self):
        reason = self.ksp.getConvergedReason()
        self.iterations = self.ksp.getIterationNumber()
        self.total_iterations += self.iterations
        self.reason = _REASONS.get(reason, str(reason))
        if reason < 0:
            raise FlowSolveError(
                f"flow KSP ({self.ksp.getType()}/{self.ksp.getPC().getType()}) failed: "
                f"{self.reason} after {self.iterations} iterations, residual norm "
                f"{self.ksp.getResidualNorm():.3e}"
            )

    def destroy(self):
        self.ksp.destroy()
        self.A.destroy()
        for v in (self._rhs, self._work, self._flux, self._prescribed, self._free, self._du):
            v.destroy()
