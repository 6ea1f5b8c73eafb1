"""The peridynamic family on a regular grid: neighbour offsets within the horizon and the
quadrature that turns the horizon integrals of the paper (Eqs. 2.6, 2.11, 2.26) into sums.

Every point of a regular grid has the same family of offsets (di, dj) with
|xi| = dx sqrt(di^2 + dj^2) <= delta = m_r dx. A horizon integral of f(xi) dV becomes
sum_k f(xi_k) beta_k V_j, with V_j = dx^2 (zero for a point outside the body) and a
quadrature factor beta_k per offset:

- ``full-volume``: beta_k = 1, the one-point rule of the paper.
- ``moment-fitted`` (default): beta_k = 1 + c cos(4 phi_k), with c chosen so that the
  discrete family has the isotropic fourth moment of the continuous disc. A square lattice
  family is isotropic in its second moment by symmetry, not in its fourth, and the OSB
  calibration of k' and gamma (Eqs. 2.9-2.10) assumes both: with beta_k = 1 at m_r = 2 the
  uniaxial modulus comes out 14 % stiff (a 7 % fast wave) and the two shear moduli differ
  by a factor 2.5. The correction keeps the influence function w = 1 of the paper and
  changes only how the integral over the horizon is evaluated.
"""

import math
from dataclasses import dataclass

import numpy as np

#: relative tolerance for |xi| <= delta, so that m_r = 2 keeps the offsets (2, 0) exactly.
HORIZON_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Family:
    """Offsets, reference bond lengths and quadrature factors of one horizon."""

    dx: float
    m_r: float
    offsets: np.ndarray      # (K, 2) integer (di, dj)
    lengths: np.ndarray      # (K,) reference bond length |xi_k|, m
    factors: np.ndarray      # (K,) quadrature factor beta_k
    quadrature: str

    @property
    def horizon(self):
        return self.m_r * self.dx

    @property
    def ghost_width(self):
        """Ghost layers a rank needs: the largest |di| or |dj| in the family."""
        return int(np.abs(self.offsets).max())

    @property
    def size(self):
        return len(self.offsets)

    @property
    def point_volume(self):
        return self.dx * self.dx

    def weighted_volume_full(self):
        """m of Eq. 2.11 for a point with its whole family inside the body."""
        return float(np.sum(self.factors * self.lengths ** 2) * self.point_volume)


def neighbour_offsets(m_r):
    """All (di, dj) != (0, 0) with di^2 + dj^2 <= m_r^2, in a fixed order."""
    reach = int(math.floor(m_r * (1.0 + HORIZON_TOLERANCE)))
    limit = (m_r * (1.0 + HORIZON_TOLERANCE)) ** 2
    offsets = [(di, dj)
               for dj in range(-reach, reach + 1)
               for di in range(-reach, reach + 1)
               if (di, dj) != (0, 0) and di * di + dj * dj <= limit]
    return np.array(offsets, dtype=np.int64)


def moment_fitted_factors(offsets):
    """beta_k = 1 + c cos(4 phi_k) making sum beta r^2 cos(4 phi) vanish (isotropic 4th moment)."""
    r2 = (offsets ** 2).sum(axis=1).astype(float)
    cos4 = np.cos(4.0 * np.arctan2(offsets[:, 1], offsets[:, 0]))
    c = -np.sum(r2 * cos4) / np.sum(r2 * cos4 ** 2)
    factors = 1.0 + c * cos4
    if np.any(factors <= 0.0):
        raise ValueError("moment-fitted quadrature gives a non-positive factor")
    return factors


def make_family(dx, m_r, quadrature="moment-fitted"):
    """The family of a horizon delta = m_r dx with the chosen quadrature."""
    offsets = neighbour_offsets(m_r)
    lengths = dx * np.sqrt((offsets ** 2).sum(axis=1).astype(float))
    if quadrature == "moment-fitted":
        factors = moment_fitted_factors(offsets)
    elif quadrature == "full-volume":
        factors = np.ones(len(offsets))
    else:
        raise ValueError(f"unknown quadrature {quadrature!r}")
    return Family(dx=dx, m_r=m_r, offsets=offsets, lengths=lengths, factors=factors,
                  quadrature=quadrature)
