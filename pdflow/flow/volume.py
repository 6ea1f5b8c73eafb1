"""The discrete fluid volume balance of the theta step, term by term.

Summing the flow rows of a step (Eq. 3.1.1 under the theta-method) over all nodes,

    1^T S (p^{n+1} - p^n) + 1^T Q^T (u^n - u^{n-1}) + dt 1^T H p_theta = dt 1^T q + b^n,

with p_theta = theta p^{n+1} + (1 - theta) p^n: H 1 = 0 (a constant pressure drives no
flow), so its term vanishes, and what is left unbalanced is the volume b^n that entered
through the prescribed (drained) nodes, whose rows are not solved. Per step this ledger adds

    injected  dt 1^T q                      (the sources)
    stored    (S 1) . (p^{n+1} - p^n)        (S symmetric: 1^T S = (S 1)^T)
    skeleton  1^T Q^T (u^n - u^{n-1})        (alpha d eps_v of the flow row: the skeleton's
                                             volume change, and in elements whose flow row
                                             keeps alpha the crack's opening too)
    out       -b^n = -sum over the prescribed rows of the step's residual
              S dp + Q^T du + dt H p_theta - dt q there

and under the content form (``ThetaStep``) a coefficient change's jump adds (S - S') p^n to
stored and (Q^T - Q'^T) u^{n-1} to skeleton (``record_content_change``), so that stored is
1^T S p and skeleton 1^T Q^T u at every step: the fluid's compression and the skeleton's
(and crack's) volume taken by fluid, with the coefficients of the step. Thus
injected - stored - skeleton - out is the sum of the free rows' residuals, which the step's
closing shift (``BalanceClosure``) makes zero to round-off. Under a cavitation floor
(``record_cavitation``) the pressure cannot fall below the floor: ``cavitated`` is the
vapour volume present (formed where the solve fell below the floor, less what liquid has
filled since), which joins the injected on the balance's side. Each rank keeps its own
partial sums (no reduction a step); ``totals`` adds them.
The prescribed rows of S and H are kept as small matrices of those rows, so the step needs
neither S nor H whole.
"""

import numpy as np
from petsc4py import PETSc

from pdflow import parallel

TERMS = ("injected", "stored", "skeleton", "out", "cavitated")


class VolumeLedger:
    """Volumes [m^2: m^3 per unit thickness] since the start, on this rank. A step reports
    its coupling and sources before the solve (``record_rhs``) and its pressures after it
    (``record_pressure``)."""

    def __init__(self, rows, local_rows, theta):
        self.rows = PETSc.IS().createGeneral(np.asarray(rows, dtype=PETSc.IntType))
        self.local_rows = local_rows
        self.theta = float(theta)
        self.local = np.zeros(len(TERMS))
        self._residual = np.zeros(len(local_rows))    # the prescribed rows' residual so far
        self._jump = np.zeros(len(local_rows))        # their share of a content jump
        self.row_sums = self.S_rows = self.H_rows = self.columns = self._b = None

    def read(self, S, H, prescribed_changed=True):
        """The row sums of S and the prescribed rows of S and H (again after each change;
        the rows only if ``prescribed_changed``, a change that touched them)."""
        if self.row_sums is None:
            self.row_sums, self._b = S.createVecLeft(), None
            start, end = S.getOwnershipRangeColumn()
            self.columns = PETSc.IS().createStride(end - start, first=start, step=1,
                                                   comm=S.getComm())
        ones = S.createVecRight()
        ones.set(1.0)
        S.mult(ones, self.row_sums)
        ones.destroy()
        if not prescribed_changed and self.S_rows is not None:
            return
        self.S_rows = S.createSubMatrix(self.rows, self.columns, submat=self.S_rows)
        self.H_rows = H.createSubMatrix(self.rows, self.columns, submat=self.H_rows)
        if self._b is None:
            self._b = self.S_rows.createVecLeft()

    def record_content_change(self, stored, skeleton):
        """A coefficient change's content jumps (S - S') p^n and (Q^T - Q'^T) u^{n-1}, paid by
        the next step."""
        for term, vec in ((1, stored), (2, skeleton)):
            values = vec.getArray(readonly=True)
            self.local[term] += float(values.sum())
            self._jump += values[self.local_rows]

    def record_rhs(self, dt, divergence, q):
        """The step's Q^T (u^n - u^{n-1}) (or None) and nodal sources (or None)."""
        self._residual[:] = self._jump
        self._jump[:] = 0.0
        if divergence is not None:
            d = divergence.getArray(readonly=True)
            self.local[2] += float(d.sum())
            self._residual += d[self.local_rows]
        if q is not None:
            source = q.getArray(readonly=True)
            self.local[0] += dt * float(source.sum())
            self._residual -= dt * source[self.local_rows]

    def record_skeleton(self, divergence):
        """More of the step's skeleton term, known after the solve (the implicit coupling's
        K p^{n+1})."""
        d = divergence.getArray(readonly=True)
        self.local[2] += float(d.sum())
        self._residual += d[self.local_rows]

    def record_cavitation(self, vapour_change):
        """The owned nodes' change of vapour volume (formed less condensed) over the step."""
        self.local[4] += float(vapour_change.sum())

    def record_pressure(self, dt, p_new, p_old, work):
        """The step's p^n -> p^{n+1}, with a work vector of p's layout (collective)."""
        p_new.copy(work)
        work.axpy(-1.0, p_old)                                  # p^{n+1} - p^n
        self.local[1] += float(np.dot(self.row_sums.getArray(readonly=True),
                                      work.getArray(readonly=True)))
        self.S_rows.mult(work, self._b)
        self._residual += self._b.getArray(readonly=True)
        work.scale(self.theta)
        work.axpy(1.0, p_old)                                   # p_theta
        self.H_rows.mult(work, self._b)
        self._residual += dt * self._b.getArray(readonly=True)
        self.local[3] -= float(self._residual.sum())

    def destroy(self):
        for obj in (self.rows, self.columns, self.S_rows, self.H_rows, self.row_sums,
                    self._b):
            if obj is not None:
                obj.destroy()


class BalanceClosure:
    """Shift p^{n+1} on the free rows by the one constant that zeroes the sum of their
    residuals, 1_f^T (b - A p) = 0: the step's fluid balance (the ledger's residual) then
    holds to round-off whatever the KSP's tolerance, by a shift of that tolerance's size.
    A is symmetric, so 1_f^T A p = (A 1_f)^T p: two local dots and one reduction a step, and
    a product when A changes (docs/design.md). ``local_rows``: the prescribed rows as
    positions in this rank's part of a Vec."""

    def __init__(self, local_rows):
        self.local_rows = np.asarray(local_rows)
        self.key = self.ones = self.weights = None
        self.total = None

    def close(self, p, rhs, A, key):
        """Shift p (the solve's answer for right-hand side rhs under operator A); ``key``
        names A's state (revision and dt), so that A 1_f is formed again only when it
        changes."""
        if self.ones is None:
            self.ones, self.weights = p.duplicate(), p.duplicate()
            self.ones.set(1.0)
            with self.ones as ones:
                ones[self.local_rows] = 0.0
        if self.key != key:
            A.mult(self.ones, self.weights)                      # A 1_f
            self.total, self.key = self.weights.sum(), key       # 1_f^T A 1_f
        if self.total == 0.0:
            return                                  # no free row: nothing to close
        ones, weights, b, values = (v.getArray(readonly=True) for v in
                                    (self.ones, self.weights, rhs, p))
        local = np.array([np.dot(ones, b) - np.dot(weights, values)])
        residual = parallel.total(p.getComm().tompi4py(), local)[0]
        p.axpy(residual / self.total, self.ones)

    def destroy(self):
        for v in (self.ones, self.weights):
            if v is not None:
                v.destroy()
