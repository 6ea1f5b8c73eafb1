"""The analytical dynamic consolidation column (pdflow.analysis.consolidation) against
independent facts: known transform pairs, the ODEs and boundary conditions in the Laplace
domain, the undrained wave speed and pressure plateau, the d'Alembert solution of the dry
rod, the drained settlement, and agreement of the inversion methods.

Run with -s to see the measured numbers.
"""

import time

import numpy as np
import pytest

from pdflow.analysis.consolidation import (
    Column,
    invert_dehoog,
    invert_durbin,
    invert_talbot,
    soil_column,
)

WINDOW = 0.02  # s: the paper's comparison window, about three pressure cycles
TIMES = np.linspace(0.0, WINDOW, 2001)[1:]


def relative_l2(value, reference):
    return np.linalg.norm(value - reference) / np.linalg.norm(reference)


@pytest.fixture(scope="module", params=["consistent", "printed"])
def column(request):
    return soil_column(request.param)


@pytest.fixture(scope="module")
def curves(column):
    """Top displacement and bottom pressure over the window by both inversions, computed
    once per soil variant."""
    start = time.perf_counter()
    top_u = column.u(column.L, TIMES)
    elapsed = time.perf_counter() - start
    print(f"\n{column.alpha=:.4f}: u(L, t) over {TIMES.size} times by Durbin in "
          f"{elapsed * 1e3:.0f} ms")
    return {
        "u_durbin": top_u,
        "p_durbin": column.p(0.0, TIMES),
        "u_dehoog": column.u(column.L, TIMES, method="dehoog"),
        "p_dehoog": column.p(0.0, TIMES, method="dehoog"),
    }


def test_durbin_and_dehoog_agree_over_the_window(column, curves):
    """Relative L2 difference over (0, 0.02] s, u at the top and p at the bottom.

    The tolerance 1e-5 sits between the methods' own errors (aliasing 1e-8 amplified by
    at most 100, Durbin's linear interpolation on a 0.6 us grid ~ 1e-6 at the fronts, both
    measured ~1e-7) and the 1e-3..1e-2 drift of a de Hoog that has lost the waves. de Hoog
    stays valid up to about 0.04 s here; Talbot is not valid in this window (see the
    Talbot test).
    """
    du = relative_l2(curves["u_dehoog"], curves["u_durbin"])
    dp = relative_l2(curves["p_dehoog"], curves["p_durbin"])
    print(f"\ndurbin vs dehoog: u(L) {du:.2e}, p(0) {dp:.2e}")
    assert du < 1e-5
    assert dp < 1e-5


def test_fixed_degree_dehoog_loses_the_waves(column, curves):
    """Why the degree must grow: at the fixed M = 16 de Hoog drifts off Durbin by more
    than 1e-3 in p over (10, 20] ms, five to eleven transits (measured 2e-2 and 7e-3 for
    the two soils), while the growing degree stays below 1e-5 there."""
    late = TIMES > 0.01
    fixed = column.p(0.0, TIMES[late], method="dehoog", degree=16)
    drift = relative_l2(fixed, curves["p_durbin"][late])
    growing = relative_l2(curves["p_dehoog"][late], curves["p_durbin"][late])
    print(f"\nde Hoog over (10, 20] ms: M = 16 {drift:.2e}, growing M {growing:.2e}")
    assert drift > 1e-3
    assert growing < 1e-5


def test_talbot_misses_the_waves_but_not_the_consolidation(column, curves):
    """Talbot's contour leaves out the lightly damped wave poles: over the 0.02 s window
    its p(0) is off by more than 5 %. Once the waves have decayed it matches Durbin: the
    gap shrinks ten-fold per second (6e-5 over [4, 6] s, 1e-6 over [6, 8] s for the
    consistent soil), and is asserted below 1e-5 over [6, 8] s."""
    early = relative_l2(column.p(0.0, TIMES, method="talbot"), curves["p_durbin"])
    late_times = np.linspace(6.0, 8.0, 21)
    late = relative_l2(column.p(0.0, late_times, method="talbot"),
                       column.p(0.0, late_times))
    print(f"\ntalbot vs durbin: p(0) over the window {early:.2e}, over [6, 8] s {late:.2e}")
    assert early > 0.05
    assert late < 1e-5


@pytest.mark.parametrize("method", ["durbin", "dehoog", "talbot"])
def test_inversion_of_a_decaying_exponential(method):
    """1 / (s + a) -> exp(-a t), a = 300 1/s: a jump at t = 0 and a smooth decay,
    compared from t = 0.5 ms on, where Durbin's Gibbs ringing of the jump has decayed
    (1e-6 at 10 us, 7e-9 beyond 0.5 ms)."""
    inverter = {"durbin": invert_durbin, "dehoog": invert_dehoog,
                "talbot": invert_talbot}[method]
    decay = 300.0
    value = inverter(lambda s: 1.0 / (s + decay), TIMES)
    away = TIMES > 5e-4
    error = np.abs(value - np.exp(-decay * TIMES))[away].max()
    print(f"\n{method}: max error of exp(-300 t) {error:.1e}")
    assert error < 1e-6


@pytest.mark.parametrize("inverter", [invert_durbin, invert_dehoog])
def test_inversion_of_a_delayed_step(inverter):
    """exp(-s tau) / s -> H(t - tau), tau = 0.01 s: the delay is what a wave front is.
    Compared away from the jump (|t - tau| > 0.5 ms), where Gibbs ringing has decayed."""
    delay = 0.01
    value = inverter(lambda s: np.exp(-s * delay) / s, TIMES)
    away = np.abs(TIMES - delay) > 5e-4
    error = np.abs(value - (TIMES > delay))[away].max()
    print(f"\n{inverter.__name__}: max error of H(t - 0.01) away from the jump {error:.1e}")
    assert error < 1e-5


def fourth_order_derivatives(f, h):
    """First and second derivatives at the centre of five samples f[-2h..2h]."""
    first = (f[0] - 8.0 * f[1] + 8.0 * f[3] - f[4]) / (12.0 * h)
    second = (-f[0] + 16.0 * f[1] - 30.0 * f[2] + 16.0 * f[3] - f[4]) / (12.0 * h**2)
    return first, second


ONE_SIDED_WEIGHTS = np.array([-25.0, 48.0, -36.0, 16.0, -3.0]) / 12.0


@pytest.mark.parametrize("s", [50.0, 2e3 + 5e3j, 1e2 + 3e4j])
def test_laplace_solution_satisfies_odes_and_boundary_conditions(column, s):
    """Residuals of rho s^2 u = E_c u'' - alpha p' and S s p + alpha s u' = kappa p''
    by fourth-order differences, each relative to its largest term; bottom u = 0, p' = 0;
    top p = 0, E_c u' - alpha p = -P_s / s. The step is h = 0.015 sqrt(c_v / |s|), with
    c_v = kappa E_c / (E_c S + alpha^2) ~ 1.2 m^2/s: the diffusion mode, the shortest,
    then has (gamma h)^4 ~ 5e-8, and rounding in the second difference, ~eps / (gamma
    h)^2 relative, stays far below the 1e-6 tolerance."""
    consolidation = column.mobility * column.E_c / (column.E_c * column.S + column.alpha**2)
    h = 0.015 * np.sqrt(consolidation / abs(s))
    stencil = h * np.arange(-2, 3)
    residuals, pressure_gradients = [], []
    for y in (0.7, 1.9, 2.95):
        u, p = column.laplace(s, y + stencil)
        du, d2u = fourth_order_derivatives(u, h)
        dp, d2p = fourth_order_derivatives(p, h)
        momentum = (column.rho * s**2 * u[2], -column.E_c * d2u, column.alpha * dp)
        storage = (column.S * s * p[2], column.alpha * s * du, -column.mobility * d2p)
        residuals += [abs(sum(terms)) / max(abs(x) for x in terms)
                      for terms in (momentum, storage)]
        pressure_gradients.append(abs(dp))
    u_bottom, p_bottom = column.laplace(s, h * np.arange(5))
    u_top, p_top = column.laplace(s, column.L - h * np.arange(5))
    bottom_gradient = abs(ONE_SIDED_WEIGHTS @ p_bottom / h) / max(pressure_gradients)
    top_stress = column.E_c * (-ONE_SIDED_WEIGHTS @ u_top / h) - column.alpha * p_top[0]
    top_traction_error = abs(top_stress * s / column.P_s + 1.0)
    print(f"\ns = {s}, h = {h:.1e} m: ODE residuals {max(residuals):.1e}, "
          f"bottom p' {bottom_gradient:.1e}, top traction {top_traction_error:.1e}")
    assert max(residuals) < 1e-6
    assert abs(u_bottom[0]) <= 1e-12 * np.abs(u_top).max()
    assert bottom_gradient < 1e-6
    assert abs(p_top[0]) <= 1e-12 * np.abs(p_bottom).max()
    assert top_traction_error < 1e-6


def test_fast_wave_arrives_at_the_bottom_after_l_over_cu(column, curves):
    """The bottom pressure first reaches half its plateau at L / c_u within 2 % (the
    ramp is ~0.3 ms wide, 15 % of the transit). c_u = sqrt((E_c + alpha^2/S) / rho) is
    checked separately against the 1690 m/s of paper-notes section 6."""
    c_u = column.wave_speed_undrained()
    half = np.argmax(curves["p_durbin"] >= 0.5 * column.pressure_plateau(0.0))
    arrival, transit = TIMES[half], column.L / c_u
    print(f"\nc_u = {c_u:.1f} m/s, L / c_u = {transit * 1e3:.4f} ms, half-plateau at "
          f"{arrival * 1e3:.4f} ms ({arrival / transit - 1:+.2%})")
    assert arrival == pytest.approx(transit, rel=0.02)


def test_undrained_wave_speed_of_the_consistent_soil():
    """c_u = sqrt((E_c + alpha^2/S) / rho) with alpha = 1 - K/K_s, S = (alpha - n)/K_s +
    n/K_w is about 1690 m/s (paper-notes section 6); the printed alpha gives a slower
    wave, since alpha^2 / S drops from 5.0 to 4.1 GPa."""
    consistent = soil_column("consistent").wave_speed_undrained()
    printed = soil_column("printed").wave_speed_undrained()
    print(f"\nc_u: consistent {consistent:.1f} m/s, printed {printed:.1f} m/s")
    assert consistent == pytest.approx(1690.0, rel=1e-3)
    assert printed < 0.95 * consistent


def test_pressure_plateaus_match_the_undrained_estimate(column, curves):
    """p at the bottom over [1.5, 2.5] L/c_u, between the first arrival and the top's
    unloading reflection at 3 L/c_u, is 2 alpha P_s / (S E_c + alpha^2); at mid-height,
    between the incident (0.5) and reflected (1.5 L/c_u) fronts, half of it. Tolerance
    1e-3, tighter than the 2 % the ramp width alone would excuse: the fast wave's
    attenuation over 6 m and the top's drainage layer leave the plateau untouched to
    5e-5 (measured)."""
    transit = column.L / column.wave_speed_undrained()
    bottom_window = (TIMES >= 1.5 * transit) & (TIMES <= 2.5 * transit)
    bottom = curves["p_durbin"][bottom_window]
    mid_times = np.linspace(0.8, 1.2, 21) * transit
    middle = column.p(0.5 * column.L, mid_times)
    expected_bottom = column.pressure_plateau(0.0)
    expected_middle = column.pressure_plateau(0.5 * column.L)
    print(f"\nplateau: bottom {expected_bottom:.5f} Pa, measured {bottom.min():.5f}.."
          f"{bottom.max():.5f}; mid-height {expected_middle:.5f}, measured "
          f"{middle.min():.5f}..{middle.max():.5f}")
    assert expected_middle == pytest.approx(0.5 * expected_bottom)
    assert np.allclose(bottom, expected_bottom, rtol=1e-3)
    assert np.allclose(middle, expected_middle, rtol=1e-3)


def dalembert_top_displacement(t, column):
    """Top displacement of the dry rod (alpha = 0), fixed at y = 0, step traction -P_s at
    y = L: u^(L) = -P_s c tanh(s tau) / (E_c s^2), tau = L / c, c = sqrt(E_c / rho).
    With tanh(s tau) = 1 + 2 sum_n (-1)^n exp(-2 n s tau), u(L, t) = -(P_s c / E_c)
    [t + 2 sum_n (-1)^n (t - 2 n tau)_+]: slope -P_s / (rho c), a triangle wave between
    0 and -2 P_s L / E_c of period 4 tau."""
    c = np.sqrt(column.E_c / column.rho)
    tau = column.L / c
    ramps = t.copy()
    for n in range(1, int(t.max() / (2.0 * tau)) + 1):
        ramps += 2.0 * (-1.0) ** n * np.clip(t - 2.0 * n * tau, 0.0, None)
    return -column.P_s * c / column.E_c * ramps


@pytest.mark.parametrize("method", ["durbin", "dehoog"])
def test_dry_column_is_the_dalembert_rod(method):
    """alpha = 0 decouples the fluid (S kept positive): u(L, t) is the undamped triangle
    wave, to 1e-3 relative L2 over (0, 0.02] s (poles on the imaginary axis: the hardest
    case for the inversions), and p stays 0."""
    soil = soil_column("consistent")
    dry = Column(L=soil.L, E_c=soil.E_c, alpha=0.0, S=soil.S, rho=soil.rho,
                 mobility=soil.mobility, P_s=soil.P_s)
    top_u = dry.u(dry.L, TIMES, method=method)
    error = relative_l2(top_u, dalembert_top_displacement(TIMES, dry))
    bottom_p = np.abs(dry.p(0.0, TIMES, method=method)).max()
    print(f"\n{method}: dry rod vs d'Alembert {error:.1e}, max |p| {bottom_p:.1e}")
    assert error < 1e-3
    assert bottom_p < 1e-12


def test_final_value_is_the_drained_settlement(column):
    """s u^(L, s) -> -P_s L / E_c and s p^(0, s) -> 0 as s -> 0 (final-value theorem):
    the column ends drained, carrying P_s on the skeleton alone."""
    s = np.array([1e-4, 1e-6, 1e-8])
    u, _ = column.laplace(s, column.L)
    _, p = column.laplace(s, 0.0)
    settlement = (s * u).real
    expected = column.settlement_drained()
    print(f"\ns u^(L): {settlement} vs {expected:.6e}; s p^(0): {(s * p).real}")
    assert settlement[-1] == pytest.approx(expected, rel=1e-6)
    assert abs(settlement[0] - expected) > abs(settlement[-1] - expected)
    assert abs(s[-1] * p[-1]) < 1e-6 * column.P_s
