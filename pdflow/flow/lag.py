"""When a factorisation preconditioner is made again (``-flow_pc_lag N``).

A fractured run's flow matrix changes every step; block Jacobi's or ASM's factorisation of
it need not: a factor of a recent matrix still preconditions CG, whose answer is the
tolerance's whatever the preconditioner. The factor is made every N solves, and at once
when a solve takes more than twice the iterations of the first one after the last
renewal (the matrix has moved away from it) or the system was made anew.
"""

from pdflow.errors import SceneError


class PreconditionerLag:
    """The renewal rule of one solver's preconditioner (``lag`` 1: every solve)."""

    def __init__(self, lag, pc_type):
        if lag < 1:
            raise SceneError(f"flow solver option pc_lag = {lag}: allowed are integers >= 1 "
                             "(1: the preconditioner is made again at every changed matrix)")
        if lag > 1 and pc_type == "mg":
            raise SceneError(f"flow solver option pc_lag = {lag} needs a factorisation "
                             "preconditioner (bjacobi, asm): pdflow's mg updates its levels "
                             "where the coefficients changed at every step; remove pc_lag")
        self.lag = lag
        self.renewals = 0
        self._since, self._fresh, self._pending = 0, 0, True

    def renew_next(self):
        """The next solve makes the preconditioner anew (a new scale, a new pattern)."""
        self._pending = True

    def renew(self, last_iterations):
        """Whether this solve makes the preconditioner from the current matrix."""
        due = (self._pending or self._since >= self.lag
               or last_iterations > 2 * self._fresh + 1)
        if due:
            self._since, self._pending = 0, False
            self.renewals += 1
        self._since += 1
        return due

    def solved(self, renewed, iterations):
        """Book the iterations of the first solve after a renewal."""
        if renewed:
            self._fresh = iterations

    def statistics(self):
        return {"pc_lag": self.lag, "pc_renewals": self.renewals if self.lag > 1 else None}
