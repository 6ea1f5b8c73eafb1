"""Fluid and poroelastic properties of a scene's flow section: Biot coefficient, storage
coefficient, mobility, and the undrained stiffness they add to the solid.

Storage (paper-notes section 2 item 2): the paper's Eq. 2.2.2,
S = (alpha - n)(1 - alpha)/K_s + n/K_w, is right only if K_s is the drained skeleton modulus;
with K_s the grain modulus Biot's form is S = (alpha - n)/K_s + n/K_w. A scene chooses the
formula (or gives S); the same S enters the flow matrices, the stable step and the exact
solution, so a comparison is always like for like.
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class PoroProperties:
    biot: float           # alpha
    storage: float        # S, 1/Pa
    mobility: float       # k / mu_w, m^2/(Pa s)
    theta: float          # theta of the theta-method
    coupling: str         # which coupling matrix the momentum row uses: "fe" or "pd"
    preconditioner: str = "bjacobi"   # of the flow CG: "bjacobi" or "mg"


def storage_coefficient(flow):
    """S from the scene's flow section (formula named there)."""
    alpha, n = flow["biot"], flow["porosity"]
    K_s, K_w = flow["grain_bulk_modulus"], flow["fluid_bulk_modulus"]
    formula = flow["storage"]
    if formula == "paper":
        return (alpha - n) * (1.0 - alpha) / K_s + n / K_w
    if formula == "biot":
        return (alpha - n) / K_s + n / K_w
    return flow["storage_value"]


def poro_properties(flow):
    return PoroProperties(biot=flow["biot"], storage=storage_coefficient(flow),
                          mobility=flow["permeability"] / flow["viscosity"],
                          theta=flow["theta"], coupling=flow["coupling"],
                          preconditioner=flow["preconditioner"])
