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


def lattice_omega_max(family, material, extra_bulk=0.0, samples=48):
    """Highest frequency of the interior lattice over the Brillouin zone [0, pi/dx]^2."""
    k = np.linspace(0.0, np.pi / family.dx, samples)
    kx, ky = np.meshgrid(k, k)
    wavevectors = np.column_stack([kx.ravel(), ky.ravel()])
    symbol = linearised_symbol(family, material.bulk + extra_bulk, material.shear, wavevectors)
    hermitian = 0.5 * (symbol + np.conj(np.swapaxes(symbol, 1, 2)))
    lam = np.linalg.eigvalsh(hermitian).max()
    return float(np.sqrt(lam / material.rho))


def stable_step(family, material, extra_bulk=0.0, stiffness="drained"):
    """The bound of the lattice and the paper's delta/c' for the given stiffness."""
    omega = lattice_omega_max(family, material, extra_bulk)
    c = float(np.sqrt((material.constrained_modulus + extra_bulk) / material.rho))
    return StableStep(dt_critical=2.0 / omega, omega_max=omega,
                      paper_bound=family.horizon / c, wave_speed=c, stiffness=stiffness)
