"""Analytical solutions for pdflow's fracture verification: Sneddon's pressurised crack and its
finite-width stress-intensity factor, Griffith's critical pressure, the viscosity-dominated KGD
hydraulic fracture (the M-vertex) and its toughness-dominated limit (the K-vertex), Carter's
leak-off, and the elastic wave speeds (P, S, Rayleigh). The KGD fracture between the vertices
is ``kgd_mk``.

Plane strain throughout, E' = E / (1 - nu^2); SI units; crack along x, opening w across it.
The elasticity of a crack |x| < l with opening w(x) and net pressure p(x) (pressure less the
confining stress) is, in the dislocation form of the hydraulic-fracture literature (Spence &
Sharp 1985, Proc. R. Soc. A 400; Adachi & Detournay 2002, Int. J. Numer. Anal. Meth. Geomech. 26),

    (E1)  p(x) = (E' / (4 pi)) PV int_{-l}^{l} (dw/ds) / (x - s) ds,

whose sign and factor ``power_opening_pressure`` checks against Sneddon (nu = 1/2 below).
The KGD similarity solution is derived here, not copied: docs/kgd.md has the derivation, the
convergence table and the comparison with the published constants.

Pure numpy/scipy: no PETSc, no MPI, no I/O.
"""

import numpy as np
from numpy.polynomial import chebyshev
from scipy import optimize, special

# --------------------------------------------------------------------------------------
# Sneddon & Elliott (1946): uniform pressure p on the faces of a crack |x| < a, infinite body
# --------------------------------------------------------------------------------------


def sneddon_opening(x, a, p, E_prime):
    """Opening w(x) = 4 p sqrt(a^2 - x^2) / E' for |x| < a, zero outside (Sneddon & Elliott
    1946, Q. Appl. Math. 4, 'The opening of a Griffith crack under internal pressure')."""
    x = np.asarray(x, dtype=float)
    return 4.0 * p * np.sqrt(np.clip(a * a - x * x, 0.0, None)) / E_prime


def sneddon_volume(a, p, E_prime):
    """Crack volume per unit thickness, V = int w dx = 2 pi p a^2 / E' (the area of the
    ellipse of semi-axes a and 2 p a / E')."""
    return 2.0 * np.pi * p * a * a / E_prime


def sneddon_stress_intensity(a, p):
    """Mode-I stress-intensity factor K_I = p sqrt(pi a) of the pressurised crack."""
    return p * np.sqrt(np.pi * a)


def strip_factor(a, b):
    """Finite-width factor F = K_I / (p sqrt(pi a)) of a central crack of length 2a in a strip of
    width 2b (edges x = +-b free, infinitely long in y), for remote tension p or, by
    superposition (the uncracked strip under that tension has no K), for pressure p on the faces:

        F(a/b) = [1 - 0.025 (a/b)^2 + 0.06 (a/b)^4] sqrt(sec(pi a / (2 b)))

    Tada's fit (Tada, Paris & Irwin, The Stress Analysis of Cracks Handbook, 1973 and 3rd ed.
    2000, the centre-cracked strip in tension), stated there to be within 0.1 % for any a/b; its
    last factor alone is Feddersen's (1966, ASTM STP 410) secant correction. Not covered: a
    finite height (pdflow's body is a rectangle), and the opening and volume of the strip's
    crack, for which no formula could be cited exactly here.
    """
    r = np.asarray(a, dtype=float) / b
    return (1.0 - 0.025 * r**2 + 0.06 * r**4) * np.sqrt(1.0 / np.cos(0.5 * np.pi * r))


# --------------------------------------------------------------------------------------
# Griffith
# --------------------------------------------------------------------------------------


def toughness(G_c, E_prime):
    """Plane-strain fracture toughness K_Ic = sqrt(G_c E') (Irwin's G = K^2 / E')."""
    return np.sqrt(G_c * E_prime)


def griffith_pressure(G_c, E_prime, a):
    """Uniform face pressure at which the crack |x| < a in an infinite body starts to grow:
    K_I = p sqrt(pi a) = K_Ic, so p_c = sqrt(G_c E' / (pi a)). In a strip of width 2b it is
    p_c / strip_factor(a, b)."""
    return toughness(G_c, E_prime) / np.sqrt(np.pi * a)


def partly_loaded_growth_factor(a, l):
    """p(l) / p_c for a crack |x| < l whose faces carry the pressure on |x| < a only: with
    K_I = 2 p sqrt(l / pi) arcsin(a / l) (Tada, Paris & Irwin, the centre crack with a
    uniform pressure on part of its faces), K_I = K_Ic at p(l) = p_c pi / (2 sqrt(l/a)
    arcsin(a/l)), 1 at l = a and rising: the crack grows stably beyond its loaded part."""
    return np.pi / (2.0 * np.sqrt(l / a) * np.arcsin(a / l))


# --------------------------------------------------------------------------------------
# Elasticity of power-law openings (units: half-length 1, E' = 1)
# --------------------------------------------------------------------------------------


def _hilbert_power(nu, x):
    """H(x) = (1/pi) PV int_{-1}^{1} (1-s^2)^nu / (x-s) ds = c x 2F1(1/2-nu, 1; 3/2; x^2),
    c = 2 Gamma(nu+1) / (sqrt(pi) Gamma(nu+1/2)), nu > -1, and its first two x-derivatives.
    nu = 1/2 gives H = x; the tests check other nu against quadrature."""
    z, a = x * x, 0.5 - nu
    c = 2.0 * special.gamma(nu + 1.0) / (np.sqrt(np.pi) * special.gamma(nu + 0.5))
    f0 = special.hyp2f1(a, 1.0, 1.5, z)
    f1 = (2.0 * a / 3.0) * special.hyp2f1(a + 1.0, 2.0, 2.5, z)
    f2 = (8.0 * a * (a + 1.0) / 15.0) * special.hyp2f1(a + 2.0, 3.0, 3.5, z)
    return c * x * f0, c * (f0 + 2.0 * z * f1), c * (6.0 * x * f1 + 4.0 * x**3 * f2)


def power_opening_pressure(nu, xi, derivative=0):
    """Net pressure p/E' (derivative 0), or d(p/E')/dxi (derivative 1), of (E1) on the crack
    |xi| < 1 opened by w = (1 - xi^2)^nu. As w vanishes at the tips, (E1) is (1/4) dH/dxi.
    nu = 1/2 is Sneddon: w = sqrt(1 - xi^2) under the uniform p = E'/4."""
    return _hilbert_power(nu, np.abs(np.asarray(xi, dtype=float)))[1 + derivative] / 4.0


def _cauchy_polynomial(nu, chi, x, m):
    """(1/pi) PV int_{-1}^{1} (1-s^2)^nu chi(s) / (x-s) ds for polynomials chi (rows of
    chi(s)) of degree below 2m: subtracting chi(x) leaves a polynomial integrand, exact under
    Gauss-Jacobi quadrature, plus chi(x) H(x). The subtraction loses digits as x nears a node,
    so of the rules with m and m+1 nodes, which interlace, the one farther from x is used."""
    cx, results, gaps = chi(x), [], []
    for n in (m, m + 1):
        s, w = special.roots_jacobi(n, nu, nu)
        d = x[:, None] - s
        with np.errstate(divide="ignore", invalid="ignore"):  # x on a node: the other rule is used
            results.append(np.einsum("j,kij->ki", w, (chi(s)[:, None, :] - cx[:, :, None]) / d))
        gaps.append(np.abs(d).min(axis=1))
    regular = np.where(gaps[0] > gaps[1], results[0], results[1]) / np.pi
    return regular + cx * _hilbert_power(nu, x)[0]


# --------------------------------------------------------------------------------------
# KGD, viscosity dominated, zero toughness, no leak-off, no lag (the M-vertex)
# --------------------------------------------------------------------------------------
#
# Scalings (Detournay 2004; Adachi & Detournay 2002), mu' = 12 mu, Q0 the total rate:
#   L = (E' Q0^3 t^4 / mu')^(1/6),  eps = (mu' / (E' t))^(1/3),  l = gamma L,
#   w = eps L gamma W(xi),  p = eps E' P(xi),  xi = x / l.
# With V = int_0^1 W and T(xi) = int_xi^1 W, lubrication dw/dt = (1/mu') d/dx (w^3 dp/dx),
# integrated from xi to the tip, the global balance 2 int_0^l w dx = Q0 t and (E1) become
#   (K1)  W^2 dP/dxi + (2/3) xi + T / W = 0,   0 <= xi < 1
#   (K2)  2 gamma^2 V = 1
#   (K3)  P = (1/4) dH[W]/dxi
# (-W^2 dP/dxi is the fluid velocity in units of l/t: 2/3 at the tip, the tip's speed),
# free of gamma but for (K2). The M tip asymptote w = 2^(1/3) 3^(5/6) (mu' v / E')^(1/3) (l-x)^(2/3)
# with v = dl/dt = 2 l / (3 t) (Desroches et al. 1994, Proc. R. Soc. A 447) is
# W -> sqrt(3) (1 - xi^2)^(2/3), imposed exactly.
# W is expanded (after Adachi & Detournay 2002) as
#   W = sqrt(3) (1-xi^2)^(2/3) + (1-xi^2)^(5/3) sum_k A_k T_2k(xi) + B g(xi),
#   g = 4 sqrt(1-xi^2) + 2 xi^2 ln((1 - sqrt(1-xi^2)) / (1 + sqrt(1-xi^2))),  P[g] = 2 - pi |xi|,
# g carrying the kink of the pressure at the source (W^3 dP/dxi(0+) = -T(0) is a finite flux).
# (K1) is solved in least squares at Chebyshev points of [0, 1); gamma then follows from (K2).

TIP_COEFFICIENT = np.sqrt(3.0)
KGD_TERMS = 24
# A_0 ... A_23 and B of kgd_similarity(KGD_TERMS), regenerated by that call.
KGD_COEFFICIENTS = np.array([
    -2.4025756783714503e-01, -1.0039120126319252e-01, -5.8236832917524961e-02,
    -3.5373083406661579e-02, -2.4018776534928416e-02, -1.6626139977545577e-02,
    -1.1854460472526248e-02, -8.4822587186468169e-03, -6.1123348051344631e-03,
    -4.3804663980921664e-03, -3.1265507293542923e-03, -2.2031147816877861e-03,
    -1.5327891006635863e-03, -1.0442249205051030e-03, -6.9563260060224129e-04,
    -4.4854674568088089e-04, -2.7887431404315392e-04, -1.6455434562973739e-04,
    -9.1296088545178745e-05, -4.6143070733722192e-05, -2.0705230151971959e-05,
    -7.5121230020730615e-06, -1.9703152272910065e-06, -1.3619131374530146e-07,
    6.8609445497909524e-02])
# l = GAMMA_M0 L, w(0) = OMEGA_M0_INLET eps L, p(0) = PI_M0_INLET eps E', of KGD_COEFFICIENTS:
# derived here, within 1e-5 of the limit of many terms (0.615411, 1.125835, 0.544817,
# docs/kgd.md); published: gamma = 0.61524 (Adachi & Detournay 2002, their truncated series),
# w(0) = 1.13 and p(0) = 0.55 in these scalings (tests/test_fracture_exact.py).
GAMMA_M0 = 0.6154052707246211
OMEGA_M0_INLET = 1.1258397447271535
PI_M0_INLET = 0.5448211994906323


def _tip_terms(x):
    """W, T (an incomplete beta function), P and dP/dx of (1-x^2)^(2/3)."""
    nu, u = 2.0 / 3.0, 1.0 - x * x
    tail = 0.5 * special.beta(0.5, nu + 1.0) * special.betainc(nu + 1.0, 0.5, u)
    return (u**nu, tail, power_opening_pressure(nu, x), power_opening_pressure(nu, x, 1))


def _source_terms(x):
    """g, int_x^1 g (by parts), P[g] and dP[g]/dx for x >= 0 (the right limit at x = 0);
    (1-c)/(1+c) = x^2/(1+c)^2 keeps the logarithm exact at small x."""
    c = np.sqrt(1.0 - x * x)
    log = special.xlogy(x * x, x / (1.0 + c))
    tail = (4.0 / 3.0) * np.arccos(x) - (8.0 / 3.0) * x * c - (4.0 / 3.0) * x * log
    return (4.0 * c + 4.0 * log, tail, 2.0 - np.pi * x, np.full_like(x, -np.pi))


def _polynomial_terms(n, x):
    """W, T, P, dP/dx of f_k = (1-s^2)^(5/3) T_2k(s), k < n. With u = 1 - s^2:
    f' = u^(2/3) psi, psi = u phi' - (10/3) s phi;  f'' = u^(-1/3) chi, chi = u psi' - (4/3) s psi;
    and since f and f' vanish at the tips, P = H[f'] / 4 and dP/dx = H[f''] / 4."""
    coef = np.zeros((2 * n - 1, n))
    coef[2 * np.arange(n), np.arange(n)] = 1.0
    d1, d2 = chebyshev.chebder(coef, 1, axis=0), chebyshev.chebder(coef, 2, axis=0)

    def derivatives(s):
        return [chebyshev.chebval(s, c) for c in (coef, d1, d2)]

    def psi(s):
        phi, phi1, _ = derivatives(s)
        return (1.0 - s * s) * phi1 - (10.0 / 3.0) * s * phi

    def chi(s):
        phi, phi1, phi2 = derivatives(s)
        u = 1.0 - s * s
        dpsi = u * phi2 - (16.0 / 3.0) * s * phi1 - (10.0 / 3.0) * phi
        return u * dpsi - (4.0 / 3.0) * s * psi(s)

    m = n + 20
    t, w = special.roots_jacobi(m, 5.0 / 3.0, 0.0)
    s = x[:, None] + 0.5 * (1.0 - x[:, None]) * (1.0 + t)
    # int_x^1 u^(5/3) phi ds with 1 - s = (1-x)(1-t)/2: Gauss-Jacobi in t, smooth (1+s)^(5/3) phi
    tail = (0.5 * (1.0 - x)) ** (8.0 / 3.0) * np.einsum("j,kij->ki", w, (1.0 + s) ** (5.0 / 3.0)
                                                          * chebyshev.chebval(s, coef))
    return ((1.0 - x * x) ** (5.0 / 3.0) * derivatives(x)[0], tail,
            _cauchy_polynomial(2.0 / 3.0, psi, x, m) / 4.0,
            _cauchy_polynomial(-1.0 / 3.0, chi, x, m) / 4.0)


def _basis(n, xi):
    """Rows (tip, A_0 ... A_{n-1}, B) of W, T, P and dP/dxi at 0 <= xi < 1."""
    xi = np.atleast_1d(np.asarray(xi, dtype=float))
    parts = zip(_tip_terms(xi), _polynomial_terms(n, xi), _source_terms(xi))
    return [np.vstack([tip, poly, source]) for tip, poly, source in parts]


def kgd_similarity(n_terms):
    """Solve (K1) for the n_terms coefficients A_k and B (least squares at 4 n_terms + 40
    Chebyshev points and xi = 0, which carries the source condition); then gamma from (K2).
    Returns coefficients (A_k then B), gamma, omega_inlet = gamma W(0), pi_inlet = P(0) and
    the largest residual of (K1). docs/kgd.md tabulates their convergence."""
    m = 4 * n_terms + 40
    xi = np.concatenate([[0.0], 0.5 * (1.0 - np.cos(np.pi * (np.arange(m) + 0.5) / m))])
    W, T, _, dP = _basis(n_terms, xi)

    def residual(c):
        full = np.concatenate([[TIP_COEFFICIENT], c])
        w = full @ W
        return w * w * (full @ dP) + (2.0 / 3.0) * xi + (full @ T) / w

    start = np.zeros(n_terms + 1)
    start[-1] = 0.07
    fit = optimize.least_squares(residual, start, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)
    W0, T0, P0, _ = (np.concatenate([[TIP_COEFFICIENT], fit.x]) @ r[:, 0]
                     for r in _basis(n_terms, [0.0]))
    gamma = 1.0 / np.sqrt(2.0 * T0)
    return dict(coefficients=fit.x, gamma=gamma, omega_inlet=gamma * W0, pi_inlet=P0,
                residual=np.abs(fit.fun).max())


def _kgd_profile(xi, pressure):
    """W or, with pressure, P of the tabulated solution at |xi| < 1; NaN elsewhere. W is
    summed directly, with T_2k(xi) = T_k(2 xi^2 - 1): quadratures call it point by point."""
    xi = np.abs(np.asarray(xi, dtype=float))
    inside = xi < 1.0
    out = np.full(xi.shape, np.nan)
    x = xi[inside]
    if pressure:
        full = np.concatenate([[TIP_COEFFICIENT], KGD_COEFFICIENTS])
        out[inside] = full @ _basis(KGD_TERMS, x)[2]
    else:
        u = 1.0 - x * x
        out[inside] = (TIP_COEFFICIENT * u ** (2.0 / 3.0)
                       + u ** (5.0 / 3.0) * chebyshev.chebval(1.0 - 2.0 * u, KGD_COEFFICIENTS[:-1])
                       + KGD_COEFFICIENTS[-1] * _source_terms(x)[0])
    return out


def kgd_scales(E_prime, mu, Q0, t):
    """L and eps of the M scaling, mu' = 12 mu."""
    mu_prime = 12.0 * mu
    L = (E_prime * Q0**3 * t**4 / mu_prime) ** (1.0 / 6.0)
    return L, (mu_prime / (E_prime * t)) ** (1.0 / 3.0)


def kgd_viscosity(E_prime, mu, Q0, t):
    """The viscosity-dominated KGD fracture at time t for injection at total rate Q0 (m^2/s,
    both wings) of a fluid of viscosity mu: half-length l = gamma L, inlet opening w0 and net
    pressure p0, tip speed dl/dt = 2 l / (3 t) (to compare with the Rayleigh speed), and the
    injected volume Q0 t. Valid while the toughness number (kgd_toughness_number) is small."""
    L, eps = kgd_scales(E_prime, mu, Q0, t)
    l = GAMMA_M0 * L
    return dict(l=l, w0=OMEGA_M0_INLET * eps * L, p0=PI_M0_INLET * eps * E_prime,
                tip_speed=2.0 * l / (3.0 * t), volume=Q0 * t)


def kgd_opening(x, E_prime, mu, Q0, t):
    """Opening w(x, t) = eps L gamma W(|x| / l) of the viscosity-dominated KGD fracture; zero
    outside |x| < l."""
    L, eps = kgd_scales(E_prime, mu, Q0, t)
    w = eps * L * GAMMA_M0 * _kgd_profile(np.asarray(x, dtype=float) / (GAMMA_M0 * L), False)
    return np.where(np.isnan(w), 0.0, w)


def kgd_net_pressure(x, E_prime, mu, Q0, t):
    """Net pressure p(x, t) = eps E' P(|x| / l); it falls to -infinity as (l - |x|)^(-1/3) at
    the tips; NaN outside |x| < l."""
    L, eps = kgd_scales(E_prime, mu, Q0, t)
    return eps * E_prime * _kgd_profile(np.asarray(x, dtype=float) / (GAMMA_M0 * L), True)


def kgd_toughness_number(K_Ic, E_prime, mu, Q0):
    """Dimensionless toughness K = K' / (E'^3 mu' Q0)^(1/4), K' = 4 sqrt(2/pi) K_Ic,
    mu' = 12 mu (Detournay 2004), constant in time for the KGD fracture at constant rate. K = 0
    is the M-vertex; Detournay (2004) places the viscosity-dominated regime at K below about 1
    and the toughness-dominated one above about 4 (bounds as usually quoted from that paper,
    not derived here)."""
    K_prime = 4.0 * np.sqrt(2.0 / np.pi) * K_Ic
    return K_prime / (E_prime**3 * 12.0 * mu * Q0) ** 0.25


def kgd_toughness_vertex(E_prime, K_Ic, Q0, t):
    """The K-vertex (zero viscosity): a Griffith crack under a uniform net pressure p that
    holds the injected volume Q0 t and is critical, p sqrt(pi l) = K_Ic. Its volume
    2 pi p l^2 / E' (``sneddon_volume``) = 2 sqrt(pi) K_Ic l^(3/2) / E' = Q0 t gives

        l = (E' Q0 t / (2 sqrt(pi) K_Ic))^(2/3),  p = K_Ic / sqrt(pi l),
        w(0) = 4 p l / E' = 4 K_Ic sqrt(l) / (sqrt(pi) E'),

    so l ~ t^(2/3), w(0) ~ t^(1/3), p ~ t^(-1/3); the opening is Sneddon's ellipse."""
    l = (E_prime * Q0 * t / (2.0 * np.sqrt(np.pi) * K_Ic)) ** (2.0 / 3.0)
    p = K_Ic / np.sqrt(np.pi * l)
    return {"l": l, "p": p, "w0": 4.0 * p * l / E_prime, "volume": Q0 * t}


def kgd_toughness_opening(x, E_prime, K_Ic, Q0, t):
    """The K-vertex's opening w(x, t) (zero for |x| >= l)."""
    vertex = kgd_toughness_vertex(E_prime, K_Ic, Q0, t)
    return sneddon_opening(x, vertex["l"], vertex["p"], E_prime)


# --------------------------------------------------------------------------------------
# Carter (1957): leak-off from a crack face into a half-space by one-dimensional diffusion
# --------------------------------------------------------------------------------------


def carter_coefficient(storage, mobility):
    """The fluid volume a face takes per unit area, per Pa of pressure step, per sqrt(s):
    a half-space z > 0 of storage S and diffusivity c = k / (mu S) whose face pressure steps
    by dp at t = 0 holds S dp erfc(z / (2 sqrt(c t))), whose integral over z is
    S dp 2 sqrt(c t / pi) = 2 dp sqrt(k S t / (pi mu)): Carter's sqrt(t) law, compressibility-
    controlled (Howard & Fast 1957, Drilling and Production Practice, API, App. by Carter)."""
    return 2.0 * np.sqrt(storage * mobility / np.pi)


def carter_poroelastic(storage, biot, constrained_modulus):
    """(S_1, gamma) of a face's leak-off into a poroelastic half-space in uniaxial strain
    (the skeleton of drained constrained modulus M held laterally by the rock around the
    thin diffusion layer). The face carries the fluid's pressure as both pore pressure and
    normal traction, sigma_zz = -p_f through the layer, so the content
    zeta = S p + alpha eps_zz = S_1 p - gamma S_1 p_f, S_1 = S + alpha^2 / M: the pressure
    p = gamma p_f + p~ is the undrained response to the traction (gamma = alpha / (M S_1),
    the loading efficiency; it changes no content) plus a diffusion of diffusivity
    k / (mu S_1) with face value (1 - gamma) p_f, whose content S_1 int p~ dz is the fluid the
    face let in. So the leak-off is (1 - gamma) times Carter's with storage S_1; at alpha = 0
    it is Carter's with S (gamma: Wang, Theory of Linear Poroelasticity, 2000)."""
    storage_1d = storage + biot ** 2 / constrained_modulus
    return storage_1d, biot / (constrained_modulus * storage_1d)


def carter_leaked(t, step_times, steps, storage, mobility):
    """Volume per unit face area taken by time t when the face pressure changes by
    ``steps[k]`` at ``step_times[k]`` (Duhamel's sum of the step response); steps after t
    count nothing."""
    step_times, steps = np.asarray(step_times, dtype=float), np.asarray(steps, dtype=float)
    elapsed = np.sqrt(np.clip(t - step_times, 0.0, None))
    return carter_coefficient(storage, mobility) * float(np.sum(steps * elapsed))


# --------------------------------------------------------------------------------------
# Elastic waves, plane strain
# --------------------------------------------------------------------------------------


def elastic_wave_speeds(E, nu, rho):
    """P and S speeds c_p = sqrt((lambda + 2G) / rho) = sqrt(E (1-nu) / ((1+nu)(1-2nu) rho)),
    c_s = sqrt(G / rho), G = E / (2 (1+nu)): the in-plane waves of plane strain are the bulk
    waves of the 3D solid."""
    c_p = np.sqrt(E * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu) * rho))
    return c_p, np.sqrt(E / (2.0 * (1.0 + nu) * rho))


def rayleigh_speed(E, nu, rho):
    """Rayleigh speed c_R: the root in (0, c_s) of Rayleigh's equation
    (2 - z)^2 = 4 sqrt(1 - z) sqrt(1 - k z), z = (c / c_s)^2, k = (c_s / c_p)^2 (Rayleigh 1885;
    Achenbach, Wave Propagation in Elastic Solids, 1973, ch. 5). Squared and divided by z it is the
    cubic z^3 - 8 z^2 + (24 - 16 k) z - 16 (1 - k) = 0, which is -16 (1 - k) < 0 at z = 0 and
    1 at z = 1, so bisection on (0, 1) finds it."""
    c_p, c_s = elastic_wave_speeds(E, nu, rho)
    k = (c_s / c_p) ** 2
    z = optimize.brentq(lambda z: z**3 - 8.0 * z**2 + (24.0 - 16.0 * k) * z - 16.0 * (1.0 - k),
                        0.0, 1.0, xtol=1e-15, rtol=4.0 * np.finfo(float).eps)
    return c_s * np.sqrt(z)
