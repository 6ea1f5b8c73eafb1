"""Analytical solution of the 1D dynamic poroelastic column (paper section 4, after Schanz
& Cheng 2000), in the simplified u-p theory the paper's flow equation implies
(paper-notes section 6): no relative fluid acceleration.

Column 0 <= y <= L, y upward from the bottom; u vertical displacement (positive upward),
p pore pressure (positive in compression of the fluid), effective stress E_c u_y, total
stress sigma = E_c u_y - alpha p, with E_c = K + 4G/3 the constrained modulus:

    (1)  rho u_tt = d/dy (E_c u_y - alpha p)
    (2)  S p_t + alpha u_yt - d/dy (kappa p_y) = 0,            kappa = k / mu_w
    (3)  bottom y = 0:  u = 0,  p_y = 0        (fixed, impermeable)
    (4)  top    y = L:  p = 0,  E_c u_y - alpha p = -P_s H(t)   (drained, compressive step)

starting at rest with p = 0. Zero initial data turn (1)-(2) into ODEs in y for the Laplace
transforms u^(y, s), p^(y, s):

    (5)  rho s^2 u^ = E_c u^'' - alpha p^'
    (6)  S s p^ + alpha s u^' - kappa p^'' = 0

A mode u^ = U sinh(gamma y), p^ = P cosh(gamma y) satisfies the bottom conditions (3) for
any gamma, and (5)-(6) when

    (7)  (rho s^2 - E_c g) U + alpha gamma P = 0,   alpha s gamma U + (S s - kappa g) P = 0,

g = gamma^2, i.e. when g is a root of the characteristic polynomial

    (8)  E_c kappa g^2 - (rho kappa s^2 + (E_c S + alpha^2) s) g + rho S s^3 = 0.

Its two roots are the fast (undrained) wave, g ~ s^2 / c_u^2 for small s, and the
consolidation diffusion, g ~ s / c_v; the top conditions (4) fix the two amplitudes
(``laplace``). The time signals come from a numerical Laplace inversion: Durbin's Fourier
series (``invert_durbin``, the robust default), de Hoog-Knight-Stokes continued fractions
(``invert_dehoog``) with a degree that grows with t, and Talbot (``invert_talbot``), which
is only right where the waves have died out (see ``Column``).

Pure numpy: no PETSc, no MPI.
"""

from dataclasses import dataclass

import numpy as np

INVERSION_METHODS = ("durbin", "dehoog", "talbot")


# --------------------------------------------------------------------------------------
# Numerical Laplace inversion
# --------------------------------------------------------------------------------------

def damping_for_error(rel_error, half_period):
    """Real part a of the Bromwich line for a Fourier-series inversion of period 2T.

    The series returns f(t) + sum_{n>=1} exp(-2 n a T) f(t + 2 n T) (Dubner & Abate 1968),
    so for a bounded f the aliasing error relative to max|f| is exp(-2 a T) = rel_error.
    """
    return np.log(1.0 / rel_error) / (2.0 * half_period)


def positive_times(t):
    """The times as a 1D float array; the contour methods need t > 0."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    if np.any(t <= 0.0):
        raise ValueError("de Hoog and Talbot inversions need times t > 0")
    return t


def invert_durbin(transform, t, n_terms=2**17, rel_error=1e-8, period_factor=4.0):
    """f(t) from its Laplace transform by Durbin's Fourier series, summed by one FFT.

    f(t) ~ exp(a t) / T [F(a) / 2 + sum_{k=1}^{N-1} sigma_k Re(F(a + i k pi / T)
    exp(i k pi t / T))] (Durbin 1974), period 2T = period_factor * max(t), a from
    ``rel_error`` (``damping_for_error``). The Lanczos factors sigma_k = sinc(k / N) turn
    the O(1/N) Gibbs error of a jump (f(0+) != 0, a delayed step) into O(1/N^2); they
    average f over one grid step 2T / N, far below any front of the column. The FFT gives
    the sum on the grid t_j = 2 T j / N; the requested times are linearly interpolated on
    it. The default period of four windows keeps every t in the first half period, where
    the exp(a t) amplification of the truncation error stays below rel_error**(-1/4).

    ``transform`` maps a complex array of s to the array of F(s).
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    half_period = 0.5 * period_factor * t.max()
    a = damping_for_error(rel_error, half_period)
    k = np.arange(n_terms)
    coefficients = np.asarray(transform(a + 1j * np.pi * k / half_period), dtype=complex)
    coefficients[0] *= 0.5
    coefficients *= np.sinc(k / n_terms)
    series = n_terms * np.fft.ifft(coefficients)
    grid = 2.0 * half_period * k / n_terms
    values = np.exp(a * grid) * series.real / half_period
    return np.interp(t, grid, values)


def quotient_difference_coefficients(a):
    """Continued-fraction coefficients d_0..d_2M of the power series sum a_k z^k, k <= 2M.

    The quotient-difference table of de Hoog, Knight & Stokes (1982):
    e_0^(i) = 0, q_1^(i) = a_{i+1} / a_i, e_r^(i) = q_r^(i+1) - q_r^(i) + e_{r-1}^(i+1),
    q_{r+1}^(i) = q_r^(i+1) e_r^(i+1) / e_r^(i); then d_0 = a_0, d_{2m-1} = -q_m^(0),
    d_{2m} = -e_m^(0).
    """
    n_half = (len(a) - 1) // 2
    d = np.empty(2 * n_half + 1, dtype=complex)
    d[0] = a[0]
    q = a[1:] / a[:-1]
    e = np.zeros(len(a), dtype=complex)
    for r in range(1, n_half + 1):
        e = q[1:] - q[:-1] + e[1:len(q)]
        d[2 * r - 1] = -q[0]
        d[2 * r] = -e[0]
        q = q[1:len(e)] * e[1:] / e[:-1]
    return d


def continued_fraction_value(d, z):
    """d_0 / (1 + d_1 z / (1 + ... / (1 + d_2M z))) with the de Hoog tail correction.

    Forward recurrence A_n = A_{n-1} + d_n z A_{n-2} (and B_n alike), A_{-1} = 0, A_0 = d_0,
    B_{-1} = B_0 = 1; the last step uses the remainder estimate R_2M(z) = -h [1 - sqrt(1 +
    d_2M z / h^2)], h = [1 + (d_{2M-1} - d_2M) z] / 2 (de Hoog et al. 1982) in place
    of d_2M z. Each step rescales A and B by the same factor: the ratio is unchanged and
    high degrees cannot overflow.
    """
    a_prev, a_curr = np.zeros_like(z), np.full_like(z, d[0])
    b_prev, b_curr = np.ones_like(z), np.ones_like(z)
    n_last = len(d) - 1
    for n in range(1, n_last):
        a_prev, a_curr = a_curr, a_curr + d[n] * z * a_prev
        b_prev, b_curr = b_curr, b_curr + d[n] * z * b_prev
        scale = 1.0 / np.abs(b_curr)
        a_prev, a_curr, b_prev, b_curr = (a_prev * scale, a_curr * scale,
                                          b_prev * scale, b_curr * scale)
    h = 0.5 * (1.0 + (d[n_last - 1] - d[n_last]) * z)
    remainder = -h * (1.0 - np.sqrt(1.0 + d[n_last] * z / h**2))
    return (a_curr + remainder * a_prev) / (b_curr + remainder * b_prev)


def dehoog_block(transform, t, t_block, degree, rel_error, period_factor):
    """de Hoog's series for times t in (0, t_block]: 2M+1 Fourier terms of period 2T =
    period_factor * t_block, summed as a continued fraction in z = exp(i pi t / T).

    A coefficient below double precision relative to the largest one (a field far ahead
    of its first wave, at high frequency) ends the series there: the quotient-difference
    table would divide by it, and it adds nothing to the sum.
    """
    half_period = 0.5 * period_factor * t_block
    a = damping_for_error(rel_error, half_period)
    k = np.arange(2 * degree + 1)
    coefficients = np.asarray(transform(a + 1j * np.pi * k / half_period), dtype=complex)
    coefficients[0] *= 0.5
    negligible = np.flatnonzero(
        np.abs(coefficients) <= np.finfo(float).eps * np.abs(coefficients).max())
    usable = (negligible[0] - 1) // 2 if negligible.size else degree
    if usable < 1:
        return np.zeros_like(t)
    d = quotient_difference_coefficients(coefficients[:2 * usable + 1])
    value = continued_fraction_value(d, np.exp(1j * np.pi * t / half_period))
    return np.exp(a * t) * value.real / half_period


def invert_dehoog(transform, t, degree=32, rel_error=1e-8, period_factor=2.0):
    """f(t) by de Hoog, Knight & Stokes (1982), one continued fraction per dyadic block of
    times (t_max / 2^(j+1), t_max / 2^j].

    A block's period 2T = period_factor * t_max / 2^j keeps each t within a factor two of
    T, the range where the method is accurate. ``degree`` is M, or a function of the
    block's largest time returning M: a fixed M resolves about M features over the period,
    so for signals that keep oscillating M must grow with t (``Column.dehoog_degree``).
    """
    t = positive_times(t)
    values = np.empty_like(t)
    block = np.floor(np.log2(t.max() / t)).astype(int)
    for j in np.unique(block):
        members = block == j
        t_block = t.max() / 2.0**j
        block_degree = degree(t_block) if callable(degree) else degree
        values[members] = dehoog_block(transform, t[members], t_block, block_degree,
                                       rel_error, period_factor)
    return values


def invert_talbot(transform, t, degree=32):
    """f(t) by the fixed Talbot contour (Abate & Valko 2004).

    s(theta) = r theta (cot theta + i), r = 2M / (5 t), trapezoidal rule in theta with M
    nodes. The contour wraps the negative real axis and assumes every singularity of F
    lies inside it; poles just left of the imaginary axis (lightly damped waves) above
    |Im s| ~ pi M / (5 t) lie outside and are silently left out, and a delay exp(-s tau)
    overflows on its far left.
    """
    t = positive_times(t)
    theta = np.pi * np.arange(1, degree) / degree
    cot = 1.0 / np.tan(theta)
    r = 2.0 * degree / (5.0 * t)
    s = r[:, None] * theta * (cot + 1j)
    sigma = theta + (theta * cot - 1.0) * cot
    nodes = np.exp(t[:, None] * s) * transform(s) * (1.0 + 1j * sigma)
    origin = 0.5 * np.exp(r * t) * np.asarray(transform(r + 0j)).real
    return r / degree * (origin + nodes.real.sum(axis=1))


# --------------------------------------------------------------------------------------
# The column
# --------------------------------------------------------------------------------------

def characteristic_roots(s, E_c, alpha, S, rho, mobility):
    """The two roots g = gamma^2 of Eq. (8), without cancellation.

    The larger-modulus root comes from the quadratic formula with the sign that adds, the
    other from the product of the roots, rho S s^3 / (E_c kappa).
    """
    b = rho * mobility * s**2 + (E_c * S + alpha**2) * s
    c = rho * S * s**3
    root = np.sqrt(b * b - 4.0 * E_c * mobility * c)
    q = np.where((np.conj(b) * root).real >= 0.0, b + root, b - root)
    return q / (2.0 * E_c * mobility), 2.0 * c / q


def mode_amplitudes(s, g, gamma, E_c, alpha, S, rho, mobility):
    """Amplitudes (U, P) of the mode U sinh(gamma y), P cosh(gamma y): a null vector of (7).

    Each row of (7) gives the null vector; the one with the better-conditioned diagonal
    entry is taken, normalising U = 1 or P = 1. This keeps the decoupled limit alpha = 0,
    where one row of (7) vanishes for each root, exact.
    """
    wave_diagonal = rho * s**2 - E_c * g
    flow_diagonal = S * s - mobility * g
    wave_weight = np.abs(wave_diagonal) / (np.abs(rho * s**2) + np.abs(E_c * g))
    flow_weight = np.abs(flow_diagonal) / (np.abs(S * s) + np.abs(mobility * g))
    use_flow_row = flow_weight >= wave_weight
    with np.errstate(divide="ignore", invalid="ignore"):
        pressure_per_u = -alpha * s * gamma / flow_diagonal
        u_per_pressure = -alpha * gamma / wave_diagonal
    U = np.where(use_flow_row, 1.0, u_per_pressure)
    P = np.where(use_flow_row, pressure_per_u, 1.0)
    return U, P


def scaled_hyperbolic(gamma, y, length):
    """sinh(gamma y) / cosh(gamma L) and cosh(gamma y) / cosh(gamma L) for Re gamma > 0.

    Written with exp(gamma (y - L)) and exp(-gamma (y + L)), both of modulus <= 1 on the
    column, so no overflow for large Re(s) L.
    """
    rising = np.exp(gamma * (y - length))
    falling = np.exp(-gamma * (y + length))
    norm = 1.0 + np.exp(-2.0 * gamma * length)
    return (rising - falling) / norm, (rising + falling) / norm


@dataclass(frozen=True)
class Column:
    """The dynamic poroelastic column of paper section 4 (u-p theory), SI units.

    Fields: length L [m], constrained modulus E_c = K + 4G/3 [Pa], Biot coefficient alpha,
    storage S [1/Pa], mixture density rho [kg/m^3], mobility k / mu_w [m^4/(N s)], load
    P_s [Pa] (compressive).

    Inversion methods (``u``, ``p``; keyword options go through to the inverter), measured
    on Schanz & Cheng's soil (c_u ~ 1690 m/s, transit L / c_u ~ 1.8 ms):
    - 'durbin' (default): valid over any window with 2^17 terms; the reference.
    - 'dehoog': the degree grows with t (``dehoog_degree``), one continued fraction per
      dyadic block of times; agrees with 'durbin' to ~1e-7 up to t ~ 0.04 s (about 20
      transits). Later it fails whatever the degree (tried up to M = 600): off by 6e-4
      over (0.03, 0.06] s and by 7e-3 over (0.04, 0.08] s.
    - 'talbot': the contour s = r theta (cot theta + i), r = 2M / (5t), enters Re s < 0
      only above |Im s| = pi M / (5 t). The wave poles, damped at a few 1/s, sit just left
      of the imaginary axis, so those above that height lie outside the contour and drop
      out silently (at t = 10 ms, M = 32, only the first resonance at 885 rad/s is kept):
      off by 15 % in p over the 0.02 s window, right once the waves have died out (gap
      6e-5 over [4, 6] s, 1e-6 over [6, 8] s). Kept to show that failure.
    """

    L: float
    E_c: float
    alpha: float
    S: float
    rho: float
    mobility: float
    P_s: float = 1.0

    @classmethod
    def from_moduli(cls, K, G, alpha, S, rho, k_over_mu, L=3.0, P_s=1.0):
        """Column from the drained bulk and shear moduli: E_c = K + 4 G / 3."""
        return cls(L=L, E_c=K + 4.0 * G / 3.0, alpha=alpha, S=S, rho=rho,
                   mobility=k_over_mu, P_s=P_s)

    def laplace(self, s, y):
        """Laplace transforms (u^(y, s), p^(y, s)); s and y broadcast.

        Written for Re s > 0; the same expressions continue it to Re s < 0 (Talbot), as
        they are even in each gamma_i and the principal root keeps Re gamma_i >= 0.

        u^ = sum_i C_i U_i sinh(gamma_i y) / cosh(gamma_i L), p^ likewise with cosh: the
        bottom conditions (3) hold mode by mode. At the top, p^(L) = 0 and, using it,
        E_c u^'(L) = -P_s / s:
            C_1 P_1 + C_2 P_2 = 0,  E_c (C_1 gamma_1 U_1 + C_2 gamma_2 U_2) = -P_s / s.
        """
        s = np.asarray(s, dtype=complex)
        y = np.asarray(y, dtype=float)
        params = (self.E_c, self.alpha, self.S, self.rho, self.mobility)
        g1, g2 = characteristic_roots(s, *params)
        gamma1, gamma2 = np.sqrt(g1), np.sqrt(g2)
        U1, P1 = mode_amplitudes(s, g1, gamma1, *params)
        U2, P2 = mode_amplitudes(s, g2, gamma2, *params)
        determinant = self.E_c * (P1 * gamma2 * U2 - P2 * gamma1 * U1)
        load = self.P_s / (s * determinant)
        C1, C2 = P2 * load, -P1 * load
        sh1, ch1 = scaled_hyperbolic(gamma1, y, self.L)
        sh2, ch2 = scaled_hyperbolic(gamma2, y, self.L)
        return C1 * U1 * sh1 + C2 * U2 * sh2, C1 * P1 * ch1 + C2 * P2 * ch2

    def u(self, y, t, method="durbin", **options):
        """Displacement u(y, t) [m] at the height y for the array of times t."""
        return self._invert(0, y, t, method, options)

    def p(self, y, t, method="durbin", **options):
        """Pore pressure p(y, t) [Pa] at the height y for the array of times t."""
        return self._invert(1, y, t, method, options)

    def wave_speed_undrained(self):
        """c_u = sqrt((E_c + alpha^2 / S) / rho): the fast wave, Eq. (8) as s -> 0."""
        return float(np.sqrt((self.E_c + self.alpha**2 / self.S) / self.rho))

    def settlement_drained(self):
        """Top displacement at t -> infinity: p = 0, sigma' = -P_s, u(L) = -P_s L / E_c."""
        return -self.P_s * self.L / self.E_c

    def pressure_plateau(self, y=0.0):
        """Pore pressure just after the first fast wave has reached the height y.

        Undrained, (2) integrates to S p + alpha u_y = 0, so sigma = (E_c + alpha^2 / S) u_y
        and p = alpha / (S E_c + alpha^2) (-sigma). The incident wave carries sigma = -P_s
        (the drained top layer is thin and cannot change the total stress). At the fixed
        bottom the velocity vanishes, so the reflected wave doubles the stress: p = 2
        alpha P_s / (S E_c + alpha^2) at y = 0, alpha P_s / (S E_c + alpha^2) above it
        until the reflection returns, 0 at the drained top.
        """
        incident = self.alpha * self.P_s / (self.S * self.E_c + self.alpha**2)
        if y <= 0.0:
            return 2.0 * incident
        return incident if y < self.L else 0.0

    def dehoog_degree(self, t_block):
        """de Hoog degree M for times up to t_block: 8 per fast-wave transit L / c_u, at
        least 16. The column keeps ringing, so a fixed degree drifts: M = 16 is off by
        4e-3 in p over 5-10 ms (3-6 transits) and 2e-2 over 10-20 ms, M = 32 by 5e-4 over
        10-20 ms; 8 per transit holds 1e-7 up to 0.04 s."""
        transits = t_block * self.wave_speed_undrained() / self.L
        return int(max(16, np.ceil(8.0 * transits)))

    def _invert(self, component, y, t, method, options):
        """One field (0: u, 1: p) at height y over the times t by the chosen inversion."""
        def transform(s):
            return self.laplace(s, y)[component]

        if method == "durbin":
            return invert_durbin(transform, t, **options)
        if method == "dehoog":
            return invert_dehoog(transform, t, **{"degree": self.dehoog_degree, **options})
        if method == "talbot":
            return invert_talbot(transform, t, **options)
        raise ValueError(f"unknown inversion method {method!r}; "
                         f"use one of {INVERSION_METHODS}")


SCHANZ_CHENG_SOIL = {
    "K": 210e6, "G": 98e6, "rho": 1884.0, "n": 0.48, "K_s": 11e9, "K_w": 3.3e9,
    "k_over_mu": 3.55e-9,
}
"""Schanz & Cheng's soil, paper Table 1 (paper-notes row 12), SI units."""


def schanz_cheng_soil(variant="printed"):
    """Biot coefficient and storage (alpha, S) of Schanz & Cheng's soil (paper-notes
    section 2 items 1-2).

    'printed' (default, as the consolidation scene ships): alpha = 0.7883 (paper Table 1)
    with S = (alpha - n)(1 - alpha)/K_s + n/K_w (paper Eq. 2.2.2). 'consistent':
    alpha = 1 - K/K_s with S = (alpha - n)/K_s + n/K_w.
    """
    soil = SCHANZ_CHENG_SOIL
    n, K_s, K_w = soil["n"], soil["K_s"], soil["K_w"]
    if variant == "printed":
        alpha = 0.7883
        return alpha, (alpha - n) * (1.0 - alpha) / K_s + n / K_w
    if variant == "consistent":
        alpha = 1.0 - soil["K"] / K_s
        return alpha, (alpha - n) / K_s + n / K_w
    raise ValueError(f"unknown soil variant {variant!r}; use 'printed' or 'consistent'")


def soil_column(variant="printed", L=3.0, P_s=1.0):
    """The column of paper section 4 (paper-notes row 11) made of Schanz & Cheng's soil,
    alpha and S per ``variant`` (``schanz_cheng_soil``)."""
    alpha, S = schanz_cheng_soil(variant)
    soil = SCHANZ_CHENG_SOIL
    return Column.from_moduli(K=soil["K"], G=soil["G"], alpha=alpha, S=S, rho=soil["rho"],
                              k_over_mu=soil["k_over_mu"], L=L, P_s=P_s)
