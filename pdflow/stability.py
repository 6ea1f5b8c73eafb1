"""The stable time step of the explicit central-difference update, computed for the stiffness
the discretised body really has.

Central differences are stable for dt < 2 / omega_max, omega_max the highest natural
frequency of M^-1 K. For the peridynamic lattice it follows from the dispersion relation:
a plane wave a exp(i k.x) gives rho omega^2 a = K(k) a with a 2x2 Hermitian symbol K(k) of
the linearised OSB operator (below), maximised over the Brillouin zone. The paper's
criterion dt < delta / c' (Eq. 3.13) is a rule of thumb that can be either side of it;
both are reported. A saturated body seen by an explicit step is stiffer by the undrained
bulk increment alpha^2 / S (paper-notes section 2 item 11), passed as ``extra_bulk``.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StableStep:
    dt_critical: float     # 2 / omega_max of the lattice
    omega_max: float
    paper_bound: float     # delta / c' of Eq. 3.13
    wave_speed: float      # c' used by the paper's bound
    stiffness: str         # what stiffness the bound is for
    softest: float = 0.0   # min Re eig / max Re eig of the symbol: < 0 means growing modes

    @property
    def unconditionally_unstable(self):
        """A mode of negative stiffness grows exponentially whatever dt is."""
        return self.softest < -1e-9

    def describe(self, dt):
        return (f"stable step for the {self.stiffness} lattice: dt_crit = 2/omega_max = "
                f"{self.dt_critical:.4g} s (paper's delta/c' = {self.paper_bound:.4g} s); "
                f"dt = {dt:.4g} s is {dt / self.dt_critical:.3f} of dt_crit")


def linearised_symbol(family, bulk, shear, wavevectors):
    """K(k) for each wavevector (S, 2): the 2x2 stiffness symbol of the interior lattice.

    Linearised OSB: e_ij = n.(u_j - u_i), theta_i = (2/m) sum beta r e V, and
    t = (2 kappa - 10 mu / 3) theta r / m + 8 mu e / m on each side of the bond.
    """
    V = family.point_volume
    m = family.weighted_volume_full()
    xi = family.offsets * family.dx
    n = xi / family.lengths[:, None]
    w = family.factors * V
    phase = np.exp(1j * wavevectors @ xi.T)                             # (S, K)
    g = ((w * family.lengths)[None, :, None] * n[None] * (phase - 1.0)[..., None]).sum(1)
    c1 = (2.0 * bulk - 10.0 * shear / 3.0) / m
    c2 = 8.0 * shear / m
    nn = n[:, :, None] * n[:, None, :]                                  # (K, 2, 2)
    volumetric = ((w * c1 * family.lengths)[None, :, None] * (1.0 + phase)[..., None]
                  * n[None]).sum(1)                                     # (S, 2)
    force = (2.0 / m) * volumetric[:, :, None] * g[:, None, :]
    force += 2.0 * c2 * ((w[None, :, None, None] * (phase - 1.0)[..., None, None])
                         * nn[None]).sum(1)
    return -force


def brillouin_zone(dx, samples=48):
    """Wavevectors on [0, pi/dx]^2 (the symbols are even in each component)."""
    k = np.linspace(0.0, np.pi / dx, samples)
    kx, ky = np.meshgrid(k, k)
    return np.column_stack([kx.ravel(), ky.ravel()])


def q1_storage_symbol(wavevectors, dx, storage):
    """S(k) of the assembled Q1 storage matrix: s dx^2 (2 + cos a)(2 + cos b) / 9."""
    a, b = (wavevectors * dx).T
    return storage * dx * dx * (2.0 + np.cos(a)) * (2.0 + np.cos(b)) / 9.0


def q1_divergence_symbol(wavevectors, dx, alpha):
    """Q^T(k) (S, 2): the Q1 coupling row integral alpha N_p div u, per displacement component."""
    a, b = (wavevectors * dx).T
    qx = 1j * alpha * np.sin(a) * dx * (2.0 + np.cos(b)) / 3.0
    qy = 1j * alpha * np.sin(b) * dx * (2.0 + np.cos(a)) / 3.0
    return np.column_stack([qx, qy])


def pd_pressure_symbol(family, alpha, wavevectors):
    """Force density per unit pressure of the PD pressure term (Eq. 2.14), (S, 2)."""
    V, m = family.point_volume, family.weighted_volume_full()
    xi = family.offsets * family.dx
    n = xi / family.lengths[:, None]
    phase = np.exp(1j * wavevectors @ xi.T)
    w = family.factors * V * family.lengths
    return -(2.0 * alpha / m) * ((w[None, :, None] * phase[..., None]) * n[None]).sum(1)


def undrained_coupling_symbol(family, wavevectors, alpha, storage, coupling):
    """Extra stiffness of the staggered step when the pore pressure follows the volume change
    without time to drain: p = -S^-1 Q^T u, fed back through the momentum row's coupling
    (the FE Q, or the PD pressure term); under pd-symmetric the flow row's Q^T is the PD
    term's transpose too, so the extra stiffness is Hermitian and non-negative."""
    dx = family.dx
    q = q1_divergence_symbol(wavevectors, dx, alpha)
    s = q1_storage_symbol(wavevectors, dx, storage)
    if coupling == "fe":
        momentum = np.conj(q) / (dx * dx)
    else:
        momentum = pd_pressure_symbol(family, alpha, wavevectors)
    if coupling == "pd-symmetric":      # the flow row is the PD term's transpose: V alpha theta
        q = dx * dx * np.conj(momentum)
    return momentum[:, :, None] * q[:, None, :] / s[:, None, None]


def omega_max_of(symbol, rho):
    """Largest frequency of a (possibly non-Hermitian) symbol: sqrt(max Re eig / rho), and
    the softest eigenvalue relative to the stiffest."""
    lam = np.linalg.eigvals(symbol).real
    top = lam.max()
    return float(np.sqrt(max(top, 0.0) / rho)), float(lam.min() / top)


def lattice_omega_max(family, material, samples=48):
    """Highest frequency of the interior dry lattice over the Brillouin zone."""
    k = brillouin_zone(family.dx, samples)
    symbol = linearised_symbol(family, material.bulk, material.shear, k)
    return omega_max_of(symbol, material.rho)[0]


def stable_step(family, material, surface=1.0):
    """The bound of the dry (drained) lattice, lowered by the sides' ``surface`` factor, and
    the paper's delta/c'."""
    omega = lattice_omega_max(family, material) / surface
    c = material.p_wave_speed
    return StableStep(dt_critical=2.0 / omega, omega_max=omega,
                      paper_bound=family.horizon / c, wave_speed=c, stiffness="drained")


def undrained_stable_step(family, material, alpha, storage, coupling, samples=48, surface=1.0):
    """The bound of the saturated lattice: PD stiffness plus the undrained coupling, lowered
    by the sides' ``surface`` factor."""
    k = brillouin_zone(family.dx, samples)
    symbol = linearised_symbol(family, material.bulk, material.shear, k)
    symbol = symbol + undrained_coupling_symbol(family, k, alpha, storage, coupling)
    omega, softest = omega_max_of(symbol, material.rho)
    omega /= surface
    c = float(np.sqrt((material.constrained_modulus + alpha ** 2 / storage) / material.rho))
    return StableStep(dt_critical=2.0 / omega, omega_max=omega,
                      paper_bound=family.horizon / c, wave_speed=c,
                      stiffness=f"undrained ({coupling} coupling)", softest=softest)


def finite_difference_stiffness(grid, solid):
    """K = -df/du of a one-rank solid (with its bond state), column by column from the force
    of unit displacements: central differences of the geometrically exact force at an
    amplitude 1e-9 dx, linear to round-off."""
    u = grid.da_vector.createGlobalVec()
    h = 1e-9 * grid.dx
    n = u.getSize()
    K = np.empty((n, n))
    for k in range(n):
        u.set(0.0)
        view = u.getArray()
        view[k] = h
        plus = solid.force(u).ravel().copy()
        view[k] = -h
        minus = solid.force(u).ravel().copy()
        K[:, k] = -(plus - minus) / (2.0 * h)
    u.destroy()
    return K


def assembled_body_stiffness(family, material, kinds, cells=16):
    """K of a small body of cells x cells points with the scene's family, material and side
    kinds (finite_difference_stiffness)."""
    from mpi4py import MPI
    from pdflow.grid import Grid
    from pdflow.peridynamics.solid import Solid
    grid = Grid(MPI.COMM_SELF, cells, cells, family.dx, family.ghost_width)
    solid = Solid(grid, family, material, kinds)
    K = finite_difference_stiffness(grid, solid)
    solid.destroy()
    grid.destroy()
    return K


def body_bound_ratio(family, material, kinds, cells):
    """(2/omega_max of a cells x cells assembled body) / (2/omega_max of the lattice). K is
    symmetric (clamped sides are fixed layers), so its eigenvalues are real."""
    K = assembled_body_stiffness(family, material, kinds, cells)
    lam = np.linalg.eigvalsh(0.5 * (K + K.T) / material.rho).max()
    return (2.0 / np.sqrt(lam)) / (2.0 / lattice_omega_max(family, material))


def surface_factor(family, material, kinds, cells=(12, 16)):
    """How much the sides of the body lower the stable step below the interior lattice's,
    at most 1.

    Free surfaces carry modes stiffer than any interior one (points with fewer bonds, each
    stiffer through 1/m): at m_r = 2 the bound of a free body is 0.95 of the lattice's, at
    m_r = 2.5 0.90. Surface modes live within a horizon of the side, so a small body with
    the same sides shows them; but where a free side runs between clamped or symmetry
    sides the stiffest mode runs along it, and the finite body's ratio falls towards its
    limit like 1/L^2 (forerunning sides: 0.98999 at 16 x 16, 0.98826 at 24 x 24). So the
    ratio is taken at two sizes and, when it falls with size, extrapolated in 1/L^2 to the
    infinite body (0.98688 there: below both). Symmetry sides are exact mirrors and change
    nothing."""
    small, large = cells
    r_small = body_bound_ratio(family, material, kinds, small)
    r_large = body_bound_ratio(family, material, kinds, large)
    ratio = r_large
    if r_small > r_large:
        slope = (r_small - r_large) / (1.0 / small ** 2 - 1.0 / large ** 2)
        ratio = r_large - slope / large ** 2
    return min(1.0, ratio)
