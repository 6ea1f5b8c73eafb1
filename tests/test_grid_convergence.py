"""The three-grid Richardson estimate of pdflow.analysis.grid_convergence on values whose
limit and order are known, at the unequal grid ratios of the forerunning study."""

import math

import pytest

from pdflow.analysis.grid_convergence import observed_order, richardson, verdict

GRIDS = (1 / 300, 1 / 400, 1 / 600)     # 3.33, 2.5, 1.67 mm: ratios 4/3 and 3/2


@pytest.mark.parametrize("order", [0.5, 1.0, 2.0, 3.5])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_power_law_gives_back_its_order_and_limit(order, sign):
    f = [0.7 + sign * 0.1 * (h / GRIDS[0]) ** order for h in GRIDS]   # differences ~ 1e-2
    estimate = richardson(GRIDS, f)
    assert estimate.order == pytest.approx(order, rel=1e-9)
    assert estimate.limit == pytest.approx(0.7, abs=1e-9)


def test_the_grids_may_come_in_any_order():
    f = [2.0 - 5.0 * h for h in GRIDS]
    forward = richardson(GRIDS, f)
    backward = richardson(GRIDS[::-1], f[::-1])
    assert (forward.order, forward.limit) == (backward.order, backward.limit)


def test_the_index_bounds_the_finest_grids_error_for_a_power_law():
    f = [1.0 + 30.0 * h ** 1.5 for h in GRIDS]
    estimate = richardson(GRIDS, f)
    assert abs(f[-1] - 1.0) == pytest.approx(estimate.gci / 1.25, rel=1e-9)


@pytest.mark.parametrize("values", [
    (0.74, 0.80, 0.78),        # the differences change sign
    (0.70, 0.80, 0.95),        # they grow: no positive order
    (0.50, 0.50, 0.60),        # a difference vanishes
])
def test_values_that_do_not_converge_give_no_estimate(values):
    assert observed_order(GRIDS, values) is None
    assert richardson(GRIDS, values) is None


def test_a_converged_ratio_above_one_holds_and_one_below_fails():
    above = richardson(GRIDS, [1.5 - 20 * h ** 2 for h in GRIDS])
    below = richardson(GRIDS, [0.27 + 3 * h for h in GRIDS])
    assert verdict([1.499, 1.497], above) == "holds"
    assert verdict([0.272, 0.268], below) == "fails"


def test_a_dt_spread_across_one_or_no_estimate_is_not_settled():
    estimate = richardson(GRIDS, [1.2 - 20 * h ** 2 for h in GRIDS])
    assert verdict([1.19, 0.97], estimate) == "not settled"
    assert verdict([1.3, 1.4], None) == "not settled"
    assert verdict([math.nan], estimate) == "not settled"


def test_a_limit_whose_index_crosses_one_is_not_settled():
    f = [1.02 - 40.0 * h for h in GRIDS]        # limit 1.02, finest 0.953: GCI ~ 0.08
    estimate = richardson(GRIDS, f)
    assert estimate.interval[0] < 1.0 < estimate.interval[1]
    assert verdict([f[-1]], estimate) == "not settled"
