"""Fluid and poroelastic properties of a scene's flow section: Biot coefficient, storage
coefficient, mobility, and the undrained stiffness they add to the solid.

Storage (paper-notes section 2 item 2): the paper's Eq. 2.2.2,
S = (alpha - n)(1 - alpha)/K_s + n/K_w, is right only if K_s is the drained skeleton modulus;
with K_s the grain modulus Biot's form is S = (alpha - n)/K_s + n/K_w. A scene chooses the
formula (or gives S); the same S enters the flow matrices, the stable step and the exact
solution, so a comparison is always like for like.
"""

import math
from dataclasses import dataclass

from pdflow.errors import SceneError
from pdflow.scene.definition import STIFFEST


@dataclass(frozen=True)
class PoroProperties:
    biot: float           # alpha
    storage: float        # S, 1/Pa
    mobility: float       # k / mu_w, m^2/(Pa s)
    theta: float          # theta of the theta-method
    coupling: str         # the coupling of the two rows: "fe", "pd" or "pd-symmetric"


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


def check_flow_properties(flow):
    """Refuse a flow section whose storage coefficient is not positive and finite, or so
    small that the fluid stiffens the explicit step's solid by biot^2 / S beyond any solid
    (``STIFFEST``), which only a slip of units gives. Checked when a scene is built, on
    the SI scene ``load_scene`` returns."""
    S = storage_coefficient(flow)
    if not 0.0 < S < math.inf:
        raise SceneError(f"flow.storage = {flow['storage']} gives S = {S:.4g} 1/Pa for "
                         f"biot = {flow['biot']:g}, porosity = {flow['porosity']:g}: it must be "
                         "positive and finite (choose storage: biot, or a given storage_value)")
    stiffening = flow["biot"] ** 2 / S
    if stiffening > STIFFEST:
        raise SceneError(f"flow: S = {S:.4g} 1/Pa stiffens the solid by biot^2 / S = "
                         f"{stiffening:.4g} Pa, above {STIFFEST:g} Pa (stiffer than any solid)")


def poro_properties(flow):
    return PoroProperties(biot=flow["biot"], storage=storage_coefficient(flow),
                          mobility=flow["permeability"] / flow["viscosity"],
                          theta=flow["theta"], coupling=flow["coupling"])
