"""The cavitation floor (``flow.min_pressure``): where a crack opens faster than liquid can
follow, the pressure does not fall below the floor and the opening the liquid does not fill
is vapour, which liquid fills again before the pressure rises. Each node keeps its vapour
volume V >= 0, and the pressure there is the floor while V > 0: the fluid lag's
complementarity p >= p_floor, V >= 0, V (p - p_floor) = 0."""

import numpy as np
from petsc4py import PETSc

from pdflow import parallel
from pdflow.errors import InstabilityError
from pdflow.flow import block_ic, python_pc
from pdflow.flow.volume import BalanceClosure


def project(values, floor, vapour, storage):
    """The floor as a projection after the solve, node by node (a splitting of the
    complementarity): where the solve took the pressure below the floor it is raised to it,
    and the volume that takes, storage (p_floor - p), forms vapour; where vapour is left and
    the pressure rose above the floor, the liquid fills the vapour first and the pressure
    returns towards the floor by what it filled. ``values`` (the pressures) and ``vapour``
    are changed in place; returns the vapour's change (formed less condensed)."""
    raised = np.maximum(floor - values, 0.0)
    values += raised
    formed = storage * raised
    condensed = np.minimum(vapour, storage * np.maximum(values - floor, 0.0))
    values -= np.divide(condensed, storage, out=np.zeros_like(condensed),
                        where=condensed > 0.0)
    change = formed - condensed
    vapour += change
    return change


class FloorError(InstabilityError):
    """The floor's active set did not settle, or its constrained solve failed."""

    kind = "flow-solver"


class Complementarity:
    """The floor solved in the step (``flow.cavitation: complementarity``): with the vapour
    V^{n+1} a node's source in the step's rows, A p - b = s (V^{n+1} - V^n) (A, b and the
    scale s as the step holds them), p >= p_floor, V^{n+1} >= 0, V^{n+1} (p - p_floor) = 0.
    The primal-dual active set method: on the active nodes p = p_floor, the free rows solved
    with them as prescribed values (their rows and columns out of A, the right-hand side
    lifted), V^{n+1} there the rows' residual; a node leaves the set where that is negative,
    joins it where p fell below the floor, until the set holds. It starts from the nodes
    holding vapour, so a step without vapour is the plain solve and, when its answer stays
    above the floor, nothing more. The constrained systems are solved by a KSP of their own
    (``flow_floor_``: CG, one block IC a rank), the step's own KSP and its lagged
    preconditioner left as they are."""

    #: active sets tried in a step before the step is stopped with a diagnosis
    MAX_SETS = 50

    def __init__(self, step):
        self.step = step
        self.A = self.ksp = self.blocks = None
        self._source = None
        self.sets = self.solves = self.iterations = self.max_sets = 0

    def solve(self, p, rhs, solve_plain):
        """p^{n+1} into p (its first guess on entry) from the step's rhs; ``solve_plain``
        solves the unconstrained system in place. Returns the vapour's change [m^2]."""
        step = self.step
        free = np.ones(step.vapour.size, dtype=bool)
        free[step.local_prescribed_rows()] = False
        active = free & (step.vapour > 0.0)
        if not self._anywhere(active):
            solve_plain(rhs, p)
            active = free & (p.getArray(readonly=True) < step.floor)
            if not self._anywhere(active):
                return np.zeros_like(step.vapour)
        b = rhs.duplicate()                                 # b - s V^n
        rhs.copy(b)
        with b as values:
            values -= step.system_scale() * step.vapour
        try:
            vapour = self._settle(active, free, p, b)
        finally:
            b.destroy()
        change = vapour - step.vapour
        step.vapour[:] = vapour
        return change

    def _settle(self, active, free, p, b):
        """The active set's iterations from ``active``; returns V^{n+1}."""
        step, residual = self.step, b.duplicate()
        try:
            for sets in range(1, self.MAX_SETS + 1):
                self._solve_on(active, p, b)
                step.A.mult(p, residual)
                residual.axpy(-1.0, b)
                vapour = residual.getArray(readonly=True) / step.system_scale()
                below = p.getArray(readonly=True) < step.floor
                settled = (active & (vapour > 0.0)) | (free & ~active & below)
                if not self._anywhere(settled != active):
                    self.sets += sets
                    self.max_sets = max(self.max_sets, sets)
                    return np.where(active, vapour, 0.0)
                active = settled
        finally:
            residual.destroy()
        raise FloorError(f"the cavitation floor's active set did not settle in "
                         f"{self.MAX_SETS} solves", facts={"sets": self.MAX_SETS})

    def _solve_on(self, active, p, b):
        """Solve A p = b with p = p_floor on the active nodes (their rows and columns
        replaced by the identity, b lifted by them), then close the free rows' balance."""
        step = self.step
        self._take_matrix()
        start = step.A.getOwnershipRange()[0]
        rows = (start + np.flatnonzero(active)).astype(PETSc.IntType)
        with p as values:
            values[active] = step.floor
        lifted = b.duplicate()
        b.copy(lifted)
        self.A.zeroRowsColumns(rows, diag=1.0, x=p, b=lifted)
        self.ksp.setOperators(self.A, self.A)
        self.ksp.solve(lifted, p)
        self._check()
        with p as values:
            values[active] = step.floor                     # exact: the rows are decoupled
        closed = np.union1d(step.local_prescribed_rows(), np.flatnonzero(active))
        closure = BalanceClosure(closed)
        closure.close(p, lifted, self.A, "constrained")
        closure.destroy()
        lifted.destroy()

    def _take_matrix(self):
        """The constrained system's matrix: the step's A copied into a matrix of its
        pattern, made again when the step's A was made anew in another pattern."""
        step = self.step
        if self.A is None or self._source != step.pattern_revision:
            if self.A is not None:
                self.A.destroy()
            self.A = step.A.duplicate(copy=True)
            self.A.setOption(PETSc.Mat.Option.KEEP_NONZERO_PATTERN, True)
            self._source = step.pattern_revision
            if self.ksp is None:
                self.ksp = self._create_ksp()
            elif self.blocks is not None:
                self.blocks.forget_pattern()
        else:
            step.A.copy(self.A, structure=PETSc.Mat.Structure.SAME_NONZERO_PATTERN)

    def _create_ksp(self):
        ksp = PETSc.KSP().create(comm=self.step.A.getComm())
        ksp.setOptionsPrefix("flow_floor_")
        ksp.setType("cg")
        rtol, atol, _, max_it = self.step.ksp.getTolerances()     # the step's, as given
        ksp.setTolerances(rtol=rtol, atol=atol, max_it=max_it)
        ksp.setInitialGuessNonzero(True)
        pc = ksp.getPC()
        pc.setType("bjacobi")
        if block_ic.LIBRARY is not None and block_ic.levels() in block_ic.LEVELS:
            self.blocks = block_ic.install(pc)
        else:
            database = PETSc.Options("flow_floor_")
            for name, value in (("sub_pc_type", "icc"), ("sub_pc_factor_levels", "1")):
                if not database.hasName(name):
                    database.setValue(name, value)
        ksp.setFromOptions()
        return ksp

    def _check(self):
        reason, its = self.ksp.getConvergedReason(), self.ksp.getIterationNumber()
        self.solves += 1
        self.iterations += its
        if reason < 0:
            raise FloorError(f"flow floor KSP (cg/bjacobi) failed: reason {reason} after "
                         f"{its} iterations", facts={"iterations": its})

    def _anywhere(self, mask):
        return parallel.anywhere(self.step.A.getComm().tompi4py(), bool(np.any(mask)))

    def statistics(self):
        return {"floor_sets": self.sets, "floor_solves": self.solves,
                "floor_iterations": self.iterations, "floor_sets_max": self.max_sets}

    def destroy(self):
        if self.blocks is not None:
            python_pc.release(self.blocks)
        for obj in (self.ksp, self.A):
            if obj is not None:
                obj.destroy()
