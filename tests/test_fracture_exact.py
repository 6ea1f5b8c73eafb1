"""The analytical fracture solutions (pdflow.analysis.fracture_exact) against independent facts:
quadrature of the openings, hand-computed Griffith and wave-speed numbers, the elasticity
operator against Sneddon and against direct quadrature, the KGD solution against its own
governing equations (volume, inlet flux, local mass balance, tip asymptote), the convergence of
its constants with the number of terms, and the published constants."""

import numpy as np
import pytest
from scipy import integrate

from pdflow.analysis import fracture_exact as fe
from pdflow.analysis import kgd_mk as mk

E, NU = 10e9, 0.25
E_PRIME = E / (1.0 - NU**2)  # 1.0667e10 Pa

# a KGD case of hydraulic-fracture size: water-like fluid, 1e-4 m^2/s, after 100 s
MU, Q0, T = 1e-3, 1e-4, 100.0


def hilbert(f, x):
    """(1/pi) PV int_{-1}^{1} f(s) / (x - s) ds by QUADPACK's Cauchy-weight rule."""
    value, _ = integrate.quad(f, -1.0, 1.0, weight="cauchy", wvar=x, limit=200,
                              epsabs=0.0, epsrel=1e-10)
    return -value / np.pi


def elastic_pressure(w, x, h=1e-4):
    """(E1) with E' = 1 on |x| < 1: p = (1/4) dH[w]/dx, the derivative by central difference."""
    return (hilbert(w, x + h) - hilbert(w, x - h)) / (8.0 * h)


# ---------------------------------------------------------------- Sneddon and Griffith

def test_sneddon_volume_is_the_integral_of_the_opening():
    a, p = 0.05, 1e6
    area, _ = integrate.quad(lambda x: fe.sneddon_opening(x, a, p, E_PRIME), -a, a,
                             epsabs=0.0, epsrel=1e-12)
    assert area == pytest.approx(fe.sneddon_volume(a, p, E_PRIME), rel=1e-9)
    assert fe.sneddon_volume(a, p, E_PRIME) == pytest.approx(1.47262e-6, rel=1e-5)
    assert fe.sneddon_opening([-a, 0.06], a, p, E_PRIME).tolist() == [0.0, 0.0]


def test_griffith_numbers_for_a_10_GPa_solid():
    """E = 10 GPa, nu = 0.25, G_c = 1 J/m^2, a = 5 cm: E' = 1.0667e10 Pa,
    K_Ic = sqrt(1.0667e10) = 1.0328e5 Pa m^0.5, p_c = K_Ic / sqrt(pi 0.05) = 2.6059e5 Pa."""
    assert fe.toughness(1.0, E_PRIME) == pytest.approx(1.032796e5, rel=1e-6)
    p_c = fe.griffith_pressure(1.0, E_PRIME, 0.05)
    assert p_c == pytest.approx(2.605880e5, rel=1e-6)
    assert fe.sneddon_stress_intensity(0.05, p_c) == pytest.approx(fe.toughness(1.0, E_PRIME))


def test_partly_loaded_growth_factor_from_the_crack_green_function():
    """K at the tip x = l of the crack |x| < l with unit pressure on |x| < a, by quadrature of
    the point-load weight sqrt((l + s) / (l - s)) / sqrt(pi l): the factor is p_c / p(l) in
    K terms, 1 at l = a, and pi / (2 sqrt(1.4) arcsin(1 / 1.4)) = 1.66863 at l = 1.4 a."""
    a = 0.05
    for l in (a, 1.1 * a, 1.4 * a, 3.0 * a):
        weight = lambda s: np.sqrt((l + s) / (l - s)) / np.sqrt(np.pi * l)
        K, _ = integrate.quad(weight, -a, a, epsabs=0.0, epsrel=1e-10, limit=200)
        assert fe.partly_loaded_growth_factor(a, l) == pytest.approx(np.sqrt(np.pi * a) / K,
                                                                     rel=1e-8)
    assert fe.partly_loaded_growth_factor(a, a) == pytest.approx(1.0, rel=1e-12)
    assert fe.partly_loaded_growth_factor(a, 1.4 * a) == pytest.approx(1.66863, rel=1e-5)


def test_strip_factor():
    """Tada's fit: 1 for a small crack, and at a/b = 1/2: 0.9975 sqrt(sqrt 2) = 1.18623."""
    assert fe.strip_factor(1e-4, 1.0) == pytest.approx(1.0, abs=1e-7)
    assert fe.strip_factor(0.5, 1.0) == pytest.approx(1.186234, rel=1e-6)
    assert np.all(np.diff(fe.strip_factor(np.linspace(0.0, 0.9, 10), 1.0)) > 0.0)


# ---------------------------------------------------------------- elasticity operator

@pytest.mark.parametrize("x", [0.0, 0.3, 0.7, 0.95])
def test_elliptical_opening_carries_sneddons_uniform_pressure(x):
    """w = sqrt(1 - x^2) is Sneddon's opening under p = E'/4: the sign and factor of (E1)."""
    assert fe.power_opening_pressure(0.5, x) == pytest.approx(0.25, rel=1e-12)
    assert fe.power_opening_pressure(0.5, x, 1) == pytest.approx(0.0, abs=1e-12)
    assert elastic_pressure(lambda s: np.sqrt(1.0 - s * s), x) == pytest.approx(0.25, rel=1e-6)


@pytest.mark.parametrize("nu", [2.0 / 3.0, 5.0 / 3.0, 8.0 / 3.0])
def test_power_opening_pressure_against_quadrature(nu):
    for x in (0.1, 0.5, 0.9):
        expected = elastic_pressure(lambda s: (1.0 - s * s) ** nu, x)
        assert fe.power_opening_pressure(nu, x) == pytest.approx(expected, rel=1e-6)
    # the M tip: p -> -(2^(2/3) / (6 sqrt 3)) (1 - x)^(-1/3) for w = (1 - x^2)^(2/3)
    y = 1e-9
    tip = -(2.0 ** (2.0 / 3.0) / (6.0 * np.sqrt(3.0))) * y ** (-1.0 / 3.0)
    assert fe.power_opening_pressure(2.0 / 3.0, 1.0 - y) == pytest.approx(tip, rel=1e-2)


# ---------------------------------------------------------------- KGD

@pytest.fixture(scope="module")
def kgd():
    return fe.kgd_viscosity(E_PRIME, MU, Q0, T)


def test_kgd_scalings_by_hand(kgd):
    """L = (E' Q0^3 t^4 / mu')^(1/6) = (1.0667e10 1e-12 1e8 / 0.012)^(1/6) = 21.1255 m."""
    L = (E_PRIME * Q0**3 * T**4 / (12.0 * MU)) ** (1.0 / 6.0)
    assert L == pytest.approx(21.1255, rel=1e-5)
    assert kgd["l"] == pytest.approx(fe.GAMMA_M0 * L)
    assert kgd["volume"] == pytest.approx(Q0 * T)
    later = fe.kgd_viscosity(E_PRIME, MU, Q0, T * (1.0 + 1e-6))["l"]
    assert (later - kgd["l"]) / (T * 1e-6) == pytest.approx(kgd["tip_speed"], rel=1e-5)


def test_kgd_volume_identity(kgd):
    """int_{-l}^{l} w dx = Q0 t, the opening integrated directly (not through T(0))."""
    l = kgd["l"]
    area, _ = integrate.quad(lambda x: fe.kgd_opening(x, E_PRIME, MU, Q0, T), -l, l,
                             points=[0.0], limit=200, epsrel=1e-11)
    assert area == pytest.approx(Q0 * T, rel=1e-9)
    assert fe.kgd_opening(0.0, E_PRIME, MU, Q0, T) == pytest.approx(kgd["w0"], rel=1e-12)
    assert fe.kgd_opening(1.01 * l, E_PRIME, MU, Q0, T) == 0.0
    assert np.isnan(fe.kgd_net_pressure(1.01 * l, E_PRIME, MU, Q0, T))


def test_kgd_pressure_is_the_elasticity_of_the_opening(kgd):
    """(E1) applied by quadrature to the tabulated opening gives the tabulated pressure; this
    covers the Gauss-Jacobi route of the polynomial terms and P[g] = 2 - pi |xi|. Not at
    xi = 0: the central difference across the kink of P there is off by (pi/2) B h."""
    l = kgd["l"]
    L, eps = kgd["l"] / fe.GAMMA_M0, (12.0 * MU / (E_PRIME * T)) ** (1.0 / 3.0)
    shape = lambda s: fe.kgd_opening(s * l, E_PRIME, MU, Q0, T) / (eps * L * fe.GAMMA_M0)
    for xi in (0.05, 0.55, 0.9):
        P = fe.kgd_net_pressure(xi * l, E_PRIME, MU, Q0, T) / (eps * E_PRIME)
        assert P == pytest.approx(elastic_pressure(shape, xi), rel=2e-6)
    assert fe.kgd_net_pressure(0.0, E_PRIME, MU, Q0, T) == pytest.approx(kgd["p0"], rel=1e-12)


def test_kgd_satisfies_lubrication(kgd):
    """The flux q = -(w^3 / mu') dp/dx is Q0/2 at the inlet, and dw/dt + dq/dx = 0 inside,
    to the residual of the truncated series (finite differences in x and t)."""
    l, mu_prime = kgd["l"], 12.0 * MU

    def flux(x, t=T, h=1e-5 * l):
        dp = (fe.kgd_net_pressure(x + h, E_PRIME, MU, Q0, t)
              - fe.kgd_net_pressure(x - h, E_PRIME, MU, Q0, t)) / (2.0 * h)
        return -fe.kgd_opening(x, E_PRIME, MU, Q0, t) ** 3 * dp / mu_prime

    assert flux(2e-5 * l) == pytest.approx(Q0 / 2.0, rel=2e-3)
    for xi in (0.3, 0.6, 0.9):
        x, h, dt = xi * l, 1e-3 * l, 1e-4 * T
        dw_dt = (fe.kgd_opening(x, E_PRIME, MU, Q0, T + dt)
                 - fe.kgd_opening(x, E_PRIME, MU, Q0, T - dt)) / (2.0 * dt)
        dq_dx = (flux(x + h) - flux(x - h)) / (2.0 * h)
        assert dw_dt + dq_dx == pytest.approx(0.0, abs=1e-2 * abs(dw_dt))


def test_kgd_tip_is_the_viscosity_asymptote(kgd):
    """w -> 2^(1/3) 3^(5/6) (mu' V / E')^(1/3) (l - x)^(2/3), V = dl/dt (Desroches et al. 1994)."""
    l, V = kgd["l"], kgd["tip_speed"]
    beta_m = 2.0 ** (1.0 / 3.0) * 3.0 ** (5.0 / 6.0)
    for gap in (1e-8 * l, 1e-6 * l):
        w = fe.kgd_opening(l - gap, E_PRIME, MU, Q0, T)
        assert w == pytest.approx(beta_m * (12.0 * MU * V / E_PRIME) ** (1.0 / 3.0)
                                  * gap ** (2.0 / 3.0), rel=1e-4)


@pytest.fixture(scope="module")
def series():
    return {n: fe.kgd_similarity(n) for n in (8, 16, 24)}


def test_kgd_tabulated_solution_is_rederived(series):
    """The fit again gives the tabulated solution: its opening and pressure profiles and its
    constants. Not its 25 coefficients one by one: the least-squares problem is ill-conditioned
    along directions that barely change W, so their last digits follow the machine's LAPACK
    (an AVX-512 CPU moves some by 8e-7 while W moves by 2e-9)."""
    again = series[fe.KGD_TERMS]
    xi = np.linspace(0.0, 0.999, 2000)
    W, _, P, _ = fe._basis(fe.KGD_TERMS, xi)
    fitted, tabulated = (np.concatenate([[fe.TIP_COEFFICIENT], c])
                         for c in (again["coefficients"], fe.KGD_COEFFICIENTS))
    assert np.abs((fitted - tabulated) @ W).max() < 1e-8 * np.abs(tabulated @ W).max()
    assert np.abs((fitted - tabulated) @ P).max() < 1e-7 * np.abs(tabulated @ P).max()
    assert again["gamma"] == pytest.approx(fe.GAMMA_M0, rel=1e-9)
    assert again["omega_inlet"] == pytest.approx(fe.OMEGA_M0_INLET, rel=1e-9)
    assert again["pi_inlet"] == pytest.approx(fe.PI_M0_INLET, rel=1e-9)


def test_kgd_constants_converge_with_the_number_of_terms(series):
    """Each doubling of the terms (8 -> 16 -> 24) shrinks the change of every constant, and by
    24 terms the change is below 2e-5: four digits settled (docs/kgd.md goes on to 48)."""
    for name in ("gamma", "omega_inlet", "pi_inlet"):
        first = abs(series[16][name] - series[8][name])
        second = abs(series[24][name] - series[16][name])
        assert second < 0.5 * first
        assert second < 2e-5 * series[24][name]
    assert series[24]["residual"] < series[16]["residual"] < series[8]["residual"]


def test_kgd_constants_against_the_published_ones():
    """Adachi & Detournay (2002): gamma_m0 = 0.61524 (their 7-term series; ours converges to
    0.61541, 3e-4 above, see docs/kgd.md); w(0) = 1.13 and p(0) = 0.55 in the scalings of
    kgd_viscosity, as usually quoted to two or three digits."""
    assert fe.GAMMA_M0 == pytest.approx(0.61524, rel=5e-4)
    assert fe.OMEGA_M0_INLET == pytest.approx(1.13, rel=5e-3)
    assert fe.PI_M0_INLET == pytest.approx(0.55, rel=1e-2)


def test_kgd_toughness_number_by_hand():
    """K_Ic = 1 MPa m^0.5, E' = 10 GPa, mu = 0.1 Pa s, Q0 = 1e-3 m^2/s:
    K' = 3.1915e6, (E'^3 mu' Q0)^(1/4) = (1.2e27)^(1/4) = 5.8857e6, K = 0.54226."""
    assert fe.kgd_toughness_number(1e6, 1e10, 0.1, 1e-3) == pytest.approx(0.542256, rel=1e-5)


# ---------------------------------------------------------------- KGD with toughness (MK)

def test_mk_opening_of_a_polynomial_pressure_is_sneddons_and_the_power_opening():
    """The pressure-to-opening map on its polynomial rows: P = 1 opens Sneddon's
    4 sqrt(1 - xi^2) with tail pi/4 - (xi sqrt(1-xi^2) + arcsin xi)/2 times 4; the pressure of
    w = (1 - xi^2)^(3/2) (a multiple of T_2, by power_opening_pressure) opens exactly it, with
    no sqrt at the tip."""
    xi = np.array([0.0, 0.3, 0.75, 0.99])
    W, T, tip = mk._basis(3, xi)
    assert W[0] == pytest.approx(4.0 * np.sqrt(1.0 - xi * xi), rel=1e-13)
    sneddon_tail = 4.0 * (np.pi / 4 - 0.5 * (xi * np.sqrt(1 - xi * xi) + np.arcsin(xi)))
    assert T[0] == pytest.approx(sneddon_tail, rel=1e-12)
    assert tip[0] == pytest.approx(4.0, rel=1e-14)
    beta = -fe.power_opening_pressure(1.5, 0.0)       # P = beta T_2(xi)
    assert fe.power_opening_pressure(1.5, 0.6) == pytest.approx(beta * (2 * 0.36 - 1), rel=1e-12)
    assert beta * W[1] == pytest.approx((1.0 - xi * xi) ** 1.5, rel=1e-11, abs=1e-14)
    assert beta * tip[1] == pytest.approx(0.0, abs=1e-13)


@pytest.mark.parametrize("row, pressure", [(2, lambda x: np.log1p(-x * x)), (3, np.abs)])
def test_mk_log_and_kink_openings_carry_their_pressure(row, pressure):
    """(E1) applied by quadrature to the openings of ln(1 - xi^2) and |xi| (rows after the
    two polynomials) gives those pressures back; their tails are the integrals of W."""
    def W(s):
        return mk._basis(2, [abs(s)])[0][row, 0] if abs(s) < 1.0 else 0.0

    for xi in (0.3, 0.7):
        assert elastic_pressure(W, xi) == pytest.approx(pressure(xi), rel=1e-5)
        tail, _ = integrate.quad(W, xi, 1.0, epsabs=0.0, epsrel=1e-11, limit=200)
        assert mk._basis(2, [xi])[1][row, 0] == pytest.approx(tail, rel=1e-9)


@pytest.fixture(scope="module")
def mk_case():
    K_Ic = 2.0 * (E_PRIME**3 * 12.0 * MU * Q0) ** 0.25 / (4.0 * np.sqrt(2.0 / np.pi))  # K = 2
    return K_Ic, mk.kgd_mk(E_PRIME, MU, Q0, K_Ic, T)


def test_mk_solution_holds_the_injected_volume_and_satisfies_lubrication(mk_case):
    """int w dx = Q0 t; the inlet flux is Q0/2; dw/dt + dq/dx = 0 inside (finite differences)."""
    K_Ic, solution = mk_case
    assert solution["K"] == pytest.approx(2.0, rel=1e-12)
    l, mu_prime = solution["l"], 12.0 * MU

    def opening(x, t=T):
        return mk.kgd_mk_opening(x, E_PRIME, MU, Q0, K_Ic, t)

    def flux(x, t=T, h=1e-5 * l):
        dp = (mk.kgd_mk_net_pressure(x + h, E_PRIME, MU, Q0, K_Ic, t)
              - mk.kgd_mk_net_pressure(x - h, E_PRIME, MU, Q0, K_Ic, t)) / (2.0 * h)
        return -opening(x, t) ** 3 * dp / mu_prime

    area, _ = integrate.quad(opening, -l, l, points=[0.0], limit=200, epsrel=1e-11)
    assert area == pytest.approx(Q0 * T, rel=1e-9)
    assert opening(0.0) == pytest.approx(solution["w0"], rel=1e-12)
    assert flux(2e-5 * l) == pytest.approx(Q0 / 2.0, rel=2e-3)
    for xi in (0.3, 0.6, 0.9):
        x, h, dt = xi * l, 1e-3 * l, 1e-4 * T
        dw_dt = (opening(x, T + dt) - opening(x, T - dt)) / (2.0 * dt)
        dq_dx = (flux(x + h) - flux(x - h)) / (2.0 * h)
        assert dw_dt + dq_dx == pytest.approx(0.0, abs=1e-2 * abs(dw_dt))


def test_mk_tip_is_lefm_at_the_rocks_toughness(mk_case):
    """w -> (K' / E') sqrt(l - x), K' = 4 sqrt(2/pi) K_Ic: the crack propagates critically."""
    K_Ic, solution = mk_case
    l, K_prime = solution["l"], 4.0 * np.sqrt(2.0 / np.pi) * K_Ic
    for gap in (1e-8 * l, 1e-6 * l):
        w = mk.kgd_mk_opening(l - gap, E_PRIME, MU, Q0, K_Ic, T)
        assert w == pytest.approx(K_prime / E_PRIME * np.sqrt(gap), rel=1e-3)


def test_mk_runs_from_the_m_vertex_to_the_k_vertex():
    """gamma falls with K from near the M-vertex (K = 0.5: within 1 %) to the K-vertex,
    gamma_k = (2 sqrt 2 / (pi K))^(2/3), which it meets as 1 - K^-4 (Detournay's M_k = K^-4):
    the excess at K = 5 and 10 has slope -4 in K; at K = 30 w(0) and p(0) are the K-vertex's."""
    gammas = [mk.kgd_mk_similarity(K)["gamma"] for K in (0.5, 1.0, 2.0, 4.0)]
    assert gammas[0] == pytest.approx(fe.GAMMA_M0, rel=1e-2)
    assert np.all(np.diff(gammas) < 0.0)
    excess = []
    for K in (5.0, 10.0):
        gamma_k = (2.0 * np.sqrt(2.0) / (np.pi * K)) ** (2.0 / 3.0)
        excess.append(1.0 - mk.kgd_mk_similarity(K)["gamma"] / gamma_k)
    assert excess[1] < 5e-4
    assert np.log(excess[1] / excess[0]) / np.log(2.0) == pytest.approx(-4.0, abs=0.3)
    K = 30.0
    gamma_k = (2.0 * np.sqrt(2.0) / (np.pi * K)) ** (2.0 / 3.0)
    pi_k = K / (4.0 * np.sqrt(2.0 / np.pi)) / np.sqrt(np.pi * gamma_k)
    far = mk.kgd_mk_similarity(K)
    assert far["pi_inlet"] == pytest.approx(pi_k, rel=1e-4)
    assert far["omega_inlet"] == pytest.approx(4.0 * pi_k * gamma_k, rel=1e-4)


def test_mk_constants_converge_with_the_number_of_terms():
    """At K = 2: 16 and 32 terms agree to 1e-5 in gamma, w(0), p(0); the toughness is met to
    1e-9 and the lubrication residual is below 5e-3 (a log's algebraic tail at the tip)."""
    coarse, fine = mk.kgd_mk_similarity(2.0, 16), mk.kgd_mk_similarity(2.0, 32)
    for key in ("gamma", "omega_inlet", "pi_inlet"):
        assert coarse[key] == pytest.approx(fine[key], rel=1e-5), key
    assert fine["toughness_error"] < 1e-9
    assert fine["residual"] < 5e-3
    with pytest.raises(ValueError, match="K >= 0.5"):
        mk.kgd_mk_similarity(0.3)


# ---------------------------------------------------------------- waves

def test_the_k_vertex_is_critical_and_holds_the_injected_volume():
    """Zero viscosity: the uniform-pressure crack of the injected volume is at K_I = K_Ic
    (K_I = p sqrt(pi l), Sneddon's volume 2 pi p l^2 / E'), at every time, with l ~ t^(2/3),
    w(0) ~ t^(1/3), p ~ t^(-1/3); by hand at 2 MPa m^0.5, 1e-4 m^2/s, 100 s."""
    K_Ic = 2.0e6
    vertex = fe.kgd_toughness_vertex(E_PRIME, K_Ic, Q0, T)
    l, p = vertex["l"], vertex["p"]
    assert p * np.sqrt(np.pi * l) == pytest.approx(K_Ic, rel=1e-12)
    assert fe.sneddon_volume(l, p, E_PRIME) == pytest.approx(Q0 * T, rel=1e-12)
    assert l == pytest.approx((E_PRIME * Q0 * T / (2.0 * np.sqrt(np.pi) * K_Ic)) ** (2 / 3))
    assert l == pytest.approx(6.0944, rel=1e-4)          # (1.0667e8 / 7.0898e6)^(2/3)
    area, _ = integrate.quad(lambda x: fe.kgd_toughness_opening(x, E_PRIME, K_Ic, Q0, T),
                             -l, l, epsabs=0.0, epsrel=1e-10)
    assert area == pytest.approx(Q0 * T, rel=1e-8)
    assert fe.kgd_toughness_opening(0.0, E_PRIME, K_Ic, Q0, T) == pytest.approx(vertex["w0"])
    later = fe.kgd_toughness_vertex(E_PRIME, K_Ic, Q0, 8.0 * T)
    for key, factor in (("l", 4.0), ("w0", 2.0), ("p", 0.5)):
        assert later[key] / vertex[key] == pytest.approx(factor, rel=1e-12), key


def test_wave_speeds_of_a_poisson_solid():
    """nu = 1/4: lambda = G, c_p = sqrt(3) c_s, and Rayleigh's c_R^2 = (2 - 2/sqrt(3)) c_s^2;
    E = 10 GPa, rho = 2500 kg/m^3: c_s = sqrt(4e9 / 2500) = 1264.9 m/s, c_R = 1163.0 m/s."""
    c_p, c_s = fe.elastic_wave_speeds(E, NU, 2500.0)
    assert c_s == pytest.approx(1264.911, rel=1e-6)
    assert c_p == pytest.approx(np.sqrt(3.0) * c_s, rel=1e-12)
    c_R = fe.rayleigh_speed(E, NU, 2500.0)
    assert c_R == pytest.approx(np.sqrt(2.0 - 2.0 / np.sqrt(3.0)) * c_s, rel=1e-12)
    assert c_R == pytest.approx(1162.961, rel=1e-6)


def test_rayleigh_speed_solves_rayleighs_equation_and_matches_viktorov():
    """At nu = 0 the cubic factors as (z - 2)(z^2 - 6 z + 4): c_R^2 = (3 - sqrt 5) c_s^2.
    Viktorov's (0.862 + 1.14 nu) / (1 + nu) is within 0.5 % for nu >= 0.15 (1.4 % off at 0)."""
    _, c_s = fe.elastic_wave_speeds(E, 0.0, 2500.0)
    assert fe.rayleigh_speed(E, 0.0, 2500.0) == pytest.approx(np.sqrt(3.0 - np.sqrt(5.0)) * c_s)
    for nu in np.linspace(0.0, 0.49, 15):
        c_p, c_s = fe.elastic_wave_speeds(E, nu, 2500.0)
        z, k = (fe.rayleigh_speed(E, nu, 2500.0) / c_s) ** 2, (c_s / c_p) ** 2
        assert (2.0 - z) ** 2 == pytest.approx(4.0 * np.sqrt((1.0 - z) * (1.0 - k * z)), rel=1e-10)
        if nu >= 0.15:
            assert np.sqrt(z) == pytest.approx((0.862 + 1.14 * nu) / (1.0 + nu), rel=5e-3)
