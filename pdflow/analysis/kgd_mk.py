"""The KGD hydraulic fracture between the vertices: finite toughness and viscosity, no leak-off,
no lag (the MK edge of Detournay's parametric space), as a self-similar solution derived here
and verified against both vertices (docs/kgd.md, tests/test_fracture_exact.py).

Notation and the equations (K1)-(K3) are those of ``fracture_exact``'s M-vertex.
Pure numpy/scipy: no PETSc, no MPI, no I/O.
"""

import functools

import numpy as np
from numpy.polynomial import chebyshev
from scipy import optimize

from pdflow.analysis.fracture_exact import GAMMA_M0, kgd_scales, kgd_toughness_number

# At constant rate K is constant in time, so the fracture stays self-similar in the M scaling
# of fracture_exact, (K1)-(K3) hold, and the tip is LEFM's: w -> (K'/E') sqrt(l - x), which reads
#   (K4)  W -> (K / sqrt(2 gamma)) sqrt(1 - xi^2),
# K being the toughness number. Near such a tip the lubrication flux -W^3 dP/dxi is (2/3) W (the
# tip's speed) over an opening ~ sqrt(1 - xi), so P falls to -infinity as ln(1 - xi) / (3 a^2),
# a the coefficient of (K4). The net pressure is therefore expanded, and the opening follows
# from it (the closed crack |xi| < 1 under a pressure P: Sneddon's double integral, E' = 1),
#   P = sum_k c_k T_2k(xi) + c_L ln(1 - xi^2) + c_S |xi|,
#   W(xi) = (8/pi) int_xi^1 t F(t) / sqrt(t^2 - xi^2) dt,  F(t) = int_0^{pi/2} P(t sin f) df,
# whose tip coefficient is a = (8/pi) F(1) and whose tail is T(xi) = (8/pi) int_xi^1 t F(t)
# arccos(xi / t) dt. c_L carries the tip's log, c_S the pressure's kink at the source; (K1) in
# least squares at Chebyshev points of [0, 1), with (K4) for the given K as one more equation,
# gives the c, and gamma from (K2). K -> infinity is the K-vertex, K -> 0 the M-vertex (tests).

KGD_MK_TERMS = 24
# (K4) is a constraint among (K1)'s rows: this weight holds it to 1e-9 where (K1) holds to 1e-3
TIP_WEIGHT = 1.0e3


def _pressure_rows(n, xi):
    """Rows (T_2k for k < n, ln(1 - xi^2), |xi|) of P and of dP/dxi at 0 <= xi < 1."""
    xi = np.asarray(xi, dtype=float)
    eye = np.eye(2 * n - 1)[::2]
    P = np.vstack([chebyshev.chebval(xi, eye.T), np.log1p(-xi * xi), np.abs(xi)])
    dP = np.vstack([chebyshev.chebval(xi, chebyshev.chebder(eye.T)), -2.0 * xi / (1.0 - xi * xi),
                    np.ones_like(xi)])
    return P, dP


def _crack_kernel(n, t):
    """F_j(t) = int_0^{pi/2} P_j(t sin f) df of each pressure row, t in [0, 1]. The polynomial
    rows are trigonometric polynomials of degree below 4 n in f, which the trapezoid rule over
    a period integrates exactly; the log's is pi ln((1 + sqrt(1 - t^2)) / 2), the kink's t."""
    t = np.asarray(t, dtype=float)
    f = 2.0 * np.pi * np.arange(4 * n) / (4 * n)
    angle = np.arccos(np.clip(t[..., None] * np.sin(f), -1.0, 1.0))
    poly = np.cos(2.0 * np.arange(n).reshape((n,) + (1,) * angle.ndim) * angle).mean(axis=-1)
    poly *= 0.5 * np.pi
    log = np.pi * np.log(0.5 * (1.0 + np.sqrt(np.clip(1.0 - t * t, 0.0, None))))
    return np.concatenate([poly, log[None], t[None]])


_GAUSS = np.polynomial.legendre.leggauss(64)


def _basis(n, xi):
    """Rows of W and T at 0 <= xi < 1, and the tip coefficients a_j. The substitutions make the
    integrands smooth: t^2 = xi^2 + (1 - xi^2) sin^2 h for W, t = xi + (1 - xi) sin^2 h for T."""
    xi = np.asarray(xi, dtype=float)[:, None]
    h = 0.25 * np.pi * (1.0 + _GAUSS[0])
    weights = 0.25 * np.pi * _GAUSS[1]
    u = 1.0 - xi * xi
    t = np.sqrt(xi * xi + u * np.sin(h) ** 2)
    W = (8.0 / np.pi) * np.sqrt(u[:, 0]) * ((_crack_kernel(n, t) * np.cos(h)) @ weights)
    t = xi + (1.0 - xi) * np.sin(h) ** 2
    jacobian = 2.0 * (1.0 - xi) * np.sin(h) * np.cos(h)
    T = (8.0 / np.pi) * ((_crack_kernel(n, t) * t * np.arccos(np.clip(xi / t, -1.0, 1.0))
                          * jacobian) @ weights)
    return W, T, (8.0 / np.pi) * _crack_kernel(n, np.ones(1))[:, 0]


def kgd_mk_similarity(K, n_terms=KGD_MK_TERMS):
    """The self-similar KGD fracture of toughness number K (0.5 <= K: below it the tip's layer
    is thinner than the expansion resolves; use the M-vertex). Returns the pressure
    coefficients (c_0 ... c_{n-1}, c_L, c_S), gamma, omega_inlet = gamma W(0), pi_inlet = P(0),
    the tip coefficient a, the largest residual of (K1) and the error of (K4) in K. docs/kgd.md
    tabulates the convergence in n_terms."""
    if not K >= 0.5:
        raise ValueError(f"toughness number K = {K}: the MK expansion needs K >= 0.5")
    m = 4 * n_terms + 40
    xi = np.concatenate([[0.0], 0.5 * (1.0 - np.cos(np.pi * (np.arange(m) + 0.5) / m))])
    W, T, a = _basis(n_terms, xi)
    dP = _pressure_rows(n_terms, xi)[1]

    def residual(c):
        w = c @ W
        gamma = 1.0 / np.sqrt(2.0 * (c @ T[:, 0]))
        balance = w * w * (c @ dP) + (2.0 / 3.0) * xi + (c @ T) / w
        return np.append(balance, TIP_WEIGHT * ((c @ a) * np.sqrt(2.0 * gamma) - K))

    def jacobian(c):
        w, tail, slope, volume = c @ W, c @ T, c @ dP, c @ T[:, 0]
        balance = (2.0 * w * slope - tail / (w * w)) * W + w * w * dP + T / w
        tip = a * (2.0 * volume) ** -0.25 - 0.5 * (c @ a) * (2.0 * volume) ** -1.25 * T[:, 0]
        return np.vstack([balance.T, TIP_WEIGHT * np.sqrt(2.0) * tip])

    # start from the nearer vertex's length: its tip coefficient, the log that (K1) asks of it
    tip = K / np.sqrt(2.0 * min(GAMMA_M0, (2.0 * np.sqrt(2.0) / (np.pi * K)) ** (2.0 / 3.0)))
    start = np.zeros(n_terms + 2)
    start[n_terms] = 1.0 / (3.0 * tip * tip)
    start[0] = (tip - start[n_terms] * a[n_terms]) / a[0]
    fit = optimize.least_squares(residual, start, jac=jacobian, method="lm", xtol=1e-15,
                                 ftol=1e-15, gtol=1e-15, max_nfev=200 * (n_terms + 2))
    c = fit.x
    gamma = 1.0 / np.sqrt(2.0 * (c @ T[:, 0]))
    P0 = c @ _pressure_rows(n_terms, [0.0])[0][:, 0]
    return dict(coefficients=c, gamma=gamma, omega_inlet=gamma * (c @ W[:, 0]), pi_inlet=P0,
                tip=c @ a, residual=np.abs(fit.fun[:-1]).max(),
                toughness_error=abs(fit.fun[-1]) / TIP_WEIGHT)


@functools.lru_cache(maxsize=16)
def _solution(K):
    return kgd_mk_similarity(K)


def _profile(xi, K, pressure):
    """W or, with pressure, P of the MK similarity solution at |xi| < 1; NaN elsewhere."""
    xi = np.abs(np.asarray(xi, dtype=float))
    inside = xi < 1.0
    out = np.full(xi.shape, np.nan)
    c = _solution(float(K))["coefficients"]
    rows = (_pressure_rows(KGD_MK_TERMS, xi[inside])[0] if pressure
            else _basis(KGD_MK_TERMS, xi[inside])[0])
    out[inside] = c @ rows
    return out


def kgd_mk(E_prime, mu, Q0, K_Ic, t):
    """The KGD fracture of toughness K_Ic and viscosity mu at time t (rate Q0, both wings):
    half-length l, inlet opening w0 and net pressure p0 of the MK similarity solution, its
    toughness number K, the tip speed 2 l / (3 t) and the injected volume."""
    K = float(kgd_toughness_number(K_Ic, E_prime, mu, Q0))
    solution, (L, eps) = _solution(K), kgd_scales(E_prime, mu, Q0, t)
    l = solution["gamma"] * L
    return dict(l=l, w0=solution["omega_inlet"] * eps * L, p0=solution["pi_inlet"] * eps * E_prime,
                K=K, tip_speed=2.0 * l / (3.0 * t), volume=Q0 * t)


def kgd_mk_opening(x, E_prime, mu, Q0, K_Ic, t):
    """Opening w(x, t) = eps L gamma W(|x| / l) of the MK solution; zero outside |x| < l."""
    K = float(kgd_toughness_number(K_Ic, E_prime, mu, Q0))
    gamma, (L, eps) = _solution(K)["gamma"], kgd_scales(E_prime, mu, Q0, t)
    w = eps * L * gamma * _profile(np.asarray(x, dtype=float) / (gamma * L), K, False)
    return np.where(np.isnan(w), 0.0, w)


def kgd_mk_net_pressure(x, E_prime, mu, Q0, K_Ic, t):
    """Net pressure p(x, t) = eps E' P(|x| / l) of the MK solution (a log at the tips); NaN
    outside |x| < l."""
    K = float(kgd_toughness_number(K_Ic, E_prime, mu, Q0))
    gamma, (L, eps) = _solution(K)["gamma"], kgd_scales(E_prime, mu, Q0, t)
    return eps * E_prime * _profile(np.asarray(x, dtype=float) / (gamma * L), K, True)
