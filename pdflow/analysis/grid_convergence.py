"""Grid convergence of a scalar measured on three grids: the observed order, Richardson's
limit and a grid-convergence index (Roache), for grid ratios that need not be equal
(5 / 3.33 / 2.5 / 1.67 mm are ratios 4/3 and 3/2).

With f(h) = f0 + C h^p and h1 > h2 > h3, the order p solves
(f2 - f1) / (f3 - f2) = (h1^p - h2^p) / (h2^p - h3^p); the right side rises from
ln(h1/h2) / ln(h2/h3) at p -> 0 without bound, so p is found by bisection whenever the
differences keep their sign and shrink fast enough; otherwise the three values do not
converge and no limit is given.
"""

import math
from dataclasses import dataclass

#: orders outside this range are not an asymptotic range a limit can be read from
ORDER_RANGE = (0.25, 8.0)
#: Roache's safety factor for a three-grid study with an observed order
SAFETY = 1.25


@dataclass(frozen=True)
class Richardson:
    order: float          # observed order p
    limit: float          # f0, the extrapolated value
    gci: float            # grid-convergence index of the finest value (absolute)

    @property
    def interval(self):
        return (self.limit - self.gci, self.limit + self.gci)


def _ratio_of_differences(h, p):
    h1, h2, h3 = h
    return (h1 ** p - h2 ** p) / (h2 ** p - h3 ** p)


def observed_order(h, f, tol=1e-12):
    """p of three grids ``h`` (any order) and their values ``f``; None when the differences
    change sign, vanish, or imply an order outside ORDER_RANGE (not converging)."""
    h, f = zip(*sorted(zip(h, f), reverse=True))
    e21, e32 = f[1] - f[0], f[2] - f[1]
    if e21 == 0.0 or e32 == 0.0 or (e21 > 0) != (e32 > 0):
        return None
    target = e21 / e32
    lo, hi = ORDER_RANGE
    if not _ratio_of_differences(h, lo) <= target <= _ratio_of_differences(h, hi):
        return None
    while hi - lo > tol * hi:
        mid = 0.5 * (lo + hi)
        if _ratio_of_differences(h, mid) < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def richardson(h, f):
    """The Richardson estimate of three grids, or None when they do not converge."""
    p = observed_order(h, f)
    if p is None:
        return None
    (h1, f1), (h2, f2), (h3, f3) = sorted(zip(h, f), reverse=True)
    C = (f3 - f2) / (h3 ** p - h2 ** p)
    limit = f3 - C * h3 ** p
    gci = SAFETY * abs(f3 - f2) / ((h2 / h3) ** p - 1.0)
    return Richardson(order=p, limit=limit, gci=gci)


def side_of(threshold, low, high):
    """'above' / 'below' when [low, high] lies on one side of ``threshold``, else 'across'."""
    if low > threshold:
        return "above"
    if high < threshold:
        return "below"
    return "across"


def verdict(finest_values, estimate, threshold=1.0):
    """holds / fails / not settled for the claim "the measure exceeds ``threshold``".

    With a Richardson estimate: its interval (limit +- GCI) joined with every value of the
    finest grid (its dt spread) must lie on one side. Without one the grids do not converge
    and the claim is not settled, whatever side the finest grid is on."""
    if estimate is None or not all(math.isfinite(v) for v in finest_values):
        return "not settled"
    low = min(min(finest_values), estimate.interval[0])
    high = max(max(finest_values), estimate.interval[1])
    return {"above": "holds", "below": "fails", "across": "not settled"}[
        side_of(threshold, low, high)]
