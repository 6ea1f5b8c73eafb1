"""Reservoir, transition and fracture domains from the damage field, and the flow properties
of each element (paper section 2.3, Eqs. 2.2.1-2.2.8).

Element damage is the mean nodal damage of its four corners. With thresholds c1 < c2:
reservoir where phi_e <= c1, fracture where phi_e >= c2, transition between, with the linear
indicators chi_r = (c2 - phi)/(c2 - c1), chi_f = (phi - c1)/(c2 - c1) (Eq. 2.2.6) mixing
the properties: alpha and k (alpha_f = 1 in the fracture domain). The fracture permeability
follows the cubic law k_f = a^2 / 12 (Eq. 2.2.8), or the transmissivity-preserving
k_f = a^3 / (12 dx) (paper-notes item 10), never below the reservoir's k_r.

Two fracture flows (``volume_coupling``):
- ``paper``, as printed: the storage mixes to the fluid's s_f = 1/K_w over the element's area
  (n_f = 1; paper-notes row 16 and item 9), and the fracture domain drops the flow row's
  volumetric term (Eq. 2.2.3) while the momentum row keeps alpha_f = 1, so the fluid filling
  the crack pushes its faces apart;
- ``conserved``, the content form (docs/design.md): both rows keep alpha, and the element
  keeps the rock's storage s_r with the crack's water film on top of it, which holds
  w / K_w per unit of crack length: s = s_r + chi_f a / (dx K_w). The flow row is the rate
  of the fluid content s p + alpha eps_v (``ThetaStep``'s content jumps), so a change of
  domain neither creates nor loses fluid.

Aperture (paper-notes row 15, a reconstruction): for an element straddling the crack line,
the mean over its two node columns of max(0, u_y above - u_y below); 0 elsewhere.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FractureFlow:
    c1: float
    c2: float
    permeability_law: str          # "cubic" or "transmissivity"
    reservoir_permeability: float
    reservoir_biot: float
    reservoir_storage: float
    fluid_storage: float           # s_f = 1 / K_w
    viscosity: float
    dx: float
    volume_coupling: str = "paper"   # "paper" (Eq. 2.2.3) or "conserved"


def indicators(phi, c1, c2):
    """(chi_r, chi_f) of Eq. 2.2.6, clipped to the reservoir (1, 0) and fracture (0, 1)."""
    chi_f = np.clip((phi - c1) / (c2 - c1), 0.0, 1.0)
    return 1.0 - chi_f, chi_f


def fracture_permeability(aperture, law, dx):
    """k_f of the cubic law (Eq. 2.2.8) or its transmissivity-preserving form."""
    if law == "cubic":
        return aperture ** 2 / 12.0
    return aperture ** 3 / (12.0 * dx)


def element_damage(nodal_damage_ghosted, j0, i0, shape, g):
    """Mean damage of each element's four corners; elements indexed [j, i] from (j0, i0)
    in owned coordinates of a ghosted array with ghost width g."""
    nj, ni = shape
    d = nodal_damage_ghosted
    rows, cols = slice(g + j0, g + j0 + nj), slice(g + i0, g + i0 + ni)
    up, right = slice(g + j0 + 1, g + j0 + 1 + nj), slice(g + i0 + 1, g + i0 + 1 + ni)
    return 0.25 * (d[rows, cols] + d[rows, right] + d[up, cols] + d[up, right])


def straddling_aperture(u_y_ghosted, j0, i0, shape, g, straddles):
    """Opening of elements whose bottom node row lies below and top row above the line."""
    nj, ni = shape
    rows, cols = slice(g + j0, g + j0 + nj), slice(g + i0, g + i0 + ni)
    up, right = slice(g + j0 + 1, g + j0 + 1 + nj), slice(g + i0 + 1, g + i0 + 1 + ni)
    left_gap = np.maximum(u_y_ghosted[up, cols] - u_y_ghosted[rows, cols], 0.0)
    right_gap = np.maximum(u_y_ghosted[up, right] - u_y_ghosted[rows, right], 0.0)
    return np.where(straddles, 0.5 * (left_gap + right_gap), 0.0)


def element_properties(phi_e, aperture, props):
    """(storage, mobility, biot of the flow row, biot of the momentum row) per element, for
    the fracture flow ``props.volume_coupling`` names (module docstring)."""
    chi_r, chi_f = indicators(phi_e, props.c1, props.c2)
    k_f = np.maximum(fracture_permeability(aperture, props.permeability_law, props.dx),
                     props.reservoir_permeability)
    permeability = chi_r * props.reservoir_permeability + chi_f * k_f
    momentum_biot = chi_r * props.reservoir_biot + chi_f * 1.0
    if props.volume_coupling == "conserved":
        storage = props.reservoir_storage + chi_f * aperture * props.fluid_storage / props.dx
        biot = momentum_biot
    else:
        storage = chi_r * props.reservoir_storage + chi_f * props.fluid_storage
        biot = np.where(chi_f >= 1.0, 0.0, momentum_biot)
    return storage, permeability / props.viscosity, biot, momentum_biot


def stiffest_mix(reservoir_biot, reservoir_storage, fluid_storage, volume_coupling="paper",
                 samples=201):
    """(alpha, s) of the reservoir-to-fracture mix (Eq. 2.2.6 with alpha_f = 1) whose
    undrained stiffening alpha^2 / s of the explicit step's solid is the largest: the
    reservoir itself, or a fractured element when the fluid in the crack is stiffer than the
    rock's pores (an impermeable, dry-like rock). Under ``conserved`` a fracture element
    stores s_r plus its film's a / (dx K_w), least at a closed crack (a = 0): there
    alpha_f = 1 acts on the rock's storage alone."""
    chi = np.linspace(0.0, 1.0, samples)
    alpha = (1.0 - chi) * reservoir_biot + chi
    if volume_coupling == "conserved":
        storage = np.full(chi.shape, reservoir_storage)
    else:
        storage = (1.0 - chi) * reservoir_storage + chi * fluid_storage
    k = int(np.argmax(alpha ** 2 / storage))
    if alpha[k] ** 2 / storage[k] <= reservoir_biot ** 2 / reservoir_storage:
        return reservoir_biot, reservoir_storage
    return float(alpha[k]), float(storage[k])
