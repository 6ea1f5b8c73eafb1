"""Fracture of the peridynamic solid: the energy-based critical stretch (paper Eqs. 2.17-2.24),
the bond state with its crack-path restriction and initial crack, and the measures of the
crack along a line.

Bond state: one uint8 flag per owned point and family offset (K, ny_l, nx_l), 1 intact. A
bond's two ends hold one flag each; both break in the same step because both owners compute
the same stretch bit for bit (osb.break_bonds). Flags never travel in a halo exchange, and
a decomposition into other ranks holds the same flags for the same points.
"""

import functools
from dataclasses import dataclass

import numpy as np
from scipy import integrate

from pdflow.peridynamics import osb


@functools.lru_cache(maxsize=8)  # a nested quadrature (0.3 s) that a build asks for more than once
def released_energy_factors(horizon):
    """beta = int_0^delta varpi_l^2 dz and beta' = int_0^delta varpi_l dz (Eq. 2.22) for
    w = 1 in 2D, by quadrature of their definitions (Eqs. 2.17, 2.18).

    varpi_l(z) = m_l(z) / m: the share of the weighted volume of a point at distance z from
    the crack that lies beyond it, m_l = int over the cap {xi_y > z, |xi| < delta} of |xi|^2.
    """
    m = np.pi * horizon ** 4 / 2.0

    def cap_moment(z):
        def row(y):
            half = np.sqrt(max(horizon ** 2 - y ** 2, 0.0))
            return 2.0 * half * y ** 2 + 2.0 * half ** 3 / 3.0
        return integrate.quad(row, z, horizon, epsabs=0.0, epsrel=1e-13)[0]

    share = lambda z: cap_moment(z) / m  # noqa: E731  (a one-line integrand)
    beta_prime = integrate.quad(share, 0.0, horizon, epsabs=0.0, epsrel=1e-12)[0]
    beta = integrate.quad(lambda z: share(z) ** 2, 0.0, horizon, epsabs=0.0, epsrel=1e-12)[0]
    return beta, beta_prime


def critical_stretch(G_c, material, horizon, formula="consistent"):
    """s_c of Eq. 2.24. ``consistent``: the 2D energy W = 1/2 (kappa - 5 mu/3) theta^2 + ...
    (paper-notes section 2 item 3) with beta, beta' from their definitions (item 4);
    ``printed``: (kappa - 7 mu/9), beta = 0.2192 delta, beta' = 2 delta / (5 pi) as printed."""
    kappa, mu = material.bulk, material.shear
    if formula == "printed":
        volumetric, beta, beta_prime = kappa - 7.0 * mu / 9.0, 0.2192 * horizon, \
            2.0 * horizon / (5.0 * np.pi)
    else:
        volumetric = kappa - 5.0 * mu / 3.0
        beta, beta_prime = released_energy_factors(horizon)
    return float(np.sqrt(G_c / (4.0 * volumetric * beta + 8.0 * mu * beta_prime)))


def crosses_line(y_point, y_neighbour, line_y):
    """Whether the segment between two heights crosses the line y = line_y."""
    return (y_point - line_y) * (y_neighbour - line_y) < 0.0


@dataclass
class BondState:
    """Bond flags of the owned points, what may break, and s_c."""

    intact: np.ndarray          # (K, ny_l, nx_l) uint8
    breakable: np.ndarray       # (K, ny_l, nx_l) uint8, or None: every bond may break
    critical_stretch: float


def crossing_masks(grid, family, line_y):
    """(K, ny_l, nx_l) booleans: bond k of an owned point crosses y = line_y; and the x of
    the bond's midpoint (K, ny_l, nx_l).

    Both are computed from the grid indices so that a bond's two ends get the same numbers
    bit for bit (the neighbour's height as its own coordinate, the midpoint as
    (2 i + 1 + di) dx / 2): with y + dj dx and x + di dx / 2 they could differ by an ulp, and
    an initial crack ending on a bond's midpoint cut that bond at one end only (a bond
    broken one way: non-symmetric stiffness)."""
    _, y = grid.owned_coordinates()
    i, j = np.meshgrid(np.arange(grid.xs, grid.xe), np.arange(grid.ys, grid.ye))
    crossing = np.zeros((family.size,) + y.shape, dtype=bool)
    midpoint = np.zeros((family.size,) + y.shape)
    for k, (di, dj) in enumerate(family.offsets):
        crossing[k] = crosses_line(y, (j + dj + 0.5) * grid.dx, line_y)
        midpoint[k] = (2 * i + 1 + di) * (0.5 * grid.dx)
    return crossing, midpoint


def make_bond_state(grid, family, fracture, s_c):
    """Flags from the scene: bonds may break only across the crack-path line (if given), or
    none when the crack does not propagate; bonds across the initial crack (line, x range)
    are broken from the start."""
    x, _ = grid.owned_coordinates()
    shape = (family.size,) + x.shape
    intact = np.ones(shape, dtype=np.uint8)
    breakable = None
    path = fracture["crack_path"]
    if path is not None:
        crossing, _ = crossing_masks(grid, family, path["y"])
        breakable = crossing.astype(np.uint8)
    if not fracture["propagate"]:
        breakable = np.zeros(shape, dtype=np.uint8)
    crack = fracture["initial_crack"]
    if crack is not None:
        crossing, midpoint = crossing_masks(grid, family, crack["y"])
        # a bond whose midpoint is on an end is cut whatever the rounding of dx typed
        slack = 1e-9 * grid.dx
        cut = crossing & (midpoint >= crack["from"] - slack) & (midpoint <= crack["to"] + slack)
        intact[cut] = 0
    return BondState(intact=intact, breakable=breakable, critical_stretch=s_c)


def broken_fraction_by_column(vol, family, owned, bonds, crossing, column_of_bond, nx):
    """Per grid column, the quadrature-weighted broken share of the bonds crossing a line that
    are attributed to it (by the column of the bond's midpoint): this rank's sums
    (broken, total) over its owned points, to be reduced over ranks."""
    broken = np.zeros(nx)
    total = np.zeros(nx)
    for k in range(family.size):
        nb = osb.shifted(owned, family.offsets[k])
        w = family.factors[k] * vol[nb] * crossing[k]
        columns = column_of_bond[k]
        np.add.at(total, columns[w > 0], w[w > 0])
        lost = w * (1 - bonds[k])
        np.add.at(broken, columns[lost > 0], lost[lost > 0])
    return broken, total
