"""Two runs' histories compared column by column over their common times.

The common times are A's history times within B's time span; B's values there are read off
its own history by linear interpolation, which at B's own times is B's row itself, so runs
that share their times (the same dt and history interval) are compared row by row. Per
column: the largest absolute difference, and the largest relative one, that over the
column's scale (the largest |value| of either run over the common times). A column is equal
to a tolerance when its absolute difference is at most atol + rtol x scale (numpy's
allclose with the column's scale); NaN is equal only to NaN. The time column is compared by
the span, first and last time, so a run that stopped early is not equal to a finished one.
"""

from dataclasses import dataclass

import numpy as np

#: two history times this close (relative to the span) are the same time
SAME_TIME = 1e-12


@dataclass(frozen=True)
class ColumnDifference:
    """The difference of one history column of runs A and B."""
    name: str
    absolute: float
    relative: float
    scale: float
    equal: bool


@dataclass(frozen=True)
class HistoryComparison:
    """``columns``: the differences of the columns both runs have, time first; ``only_a``,
    ``only_b``: the columns of one run only; ``times``: the common times; ``same_times``:
    whether both runs have exactly these times."""
    columns: list
    only_a: list
    only_b: list
    times: np.ndarray
    same_times: bool

    @property
    def equal(self):
        return not self.only_a and not self.only_b and len(self.times) > 0 and \
            all(c.equal for c in self.columns)

    def differing(self):
        return [c.name for c in self.columns if not c.equal]


def common_rows(times_a, times_b):
    """(a mask of A's rows at times within B's span, whether A's and B's times are the
    same)."""
    a, b = np.asarray(times_a, dtype=float), np.asarray(times_b, dtype=float)
    if a.size == 0 or b.size == 0:
        return np.zeros(a.size, dtype=bool), False
    slack = SAME_TIME * max(abs(a[-1]), abs(b[-1]), np.finfo(float).tiny)
    if a.size == b.size and np.all(np.abs(a - b) <= slack):
        return np.ones(a.size, dtype=bool), True
    return (a >= b[0] - slack) & (a <= b[-1] + slack), False


def difference(name, a, b, rtol, atol):
    """The ColumnDifference of two arrays of values at the same times."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    gap = np.abs(a - b)
    gap[np.isnan(a) & np.isnan(b)] = 0.0
    gap[np.isnan(gap)] = np.inf             # NaN against a number
    absolute = float(gap.max(initial=0.0))
    finite = np.concatenate([np.abs(a[np.isfinite(a)]), np.abs(b[np.isfinite(b)])])
    scale = float(finite.max(initial=0.0))
    relative = absolute / scale if scale > 0.0 else (0.0 if absolute == 0.0 else np.inf)
    return ColumnDifference(name, absolute, relative, scale, absolute <= atol + rtol * scale)


def compare_histories(a, b, rtol, atol=0.0):
    """The HistoryComparison of histories {column: array} A and B (each with "time")."""
    rows, same_times = common_rows(a["time"], b["time"])
    times = np.asarray(a["time"], dtype=float)[rows]
    columns = []
    if times.size:
        span = ([a["time"][0], a["time"][-1]], [b["time"][0], b["time"][-1]])
        columns.append(difference("time", *span, rtol, atol))
        for name in (n for n in a if n in b and n != "time"):
            theirs = b[name] if same_times else np.interp(times, b["time"], b[name])
            columns.append(difference(name, np.asarray(a[name])[rows], theirs, rtol, atol))
    return HistoryComparison(columns, [n for n in a if n not in b], [n for n in b if n not in a],
                             times, same_times)
