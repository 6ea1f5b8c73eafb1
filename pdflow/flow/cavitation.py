"""The cavitation floor (``flow.min_pressure``): where a crack opens faster than liquid can
follow, the pressure does not fall below the floor and the opening the liquid does not fill
is vapour, which liquid fills again before the pressure rises. Each node keeps its vapour
volume V >= 0, and the pressure there is the floor while V > 0: the fluid lag's
complementarity p >= p_floor, V >= 0, V (p - p_floor) = 0."""

import numpy as np


def project(values, floor, vapour, storage):
    """The floor as a projection after the solve, node by node (a splitting of the
    complementarity): where the solve took the pressure below the floor it is raised to it,
    and the volume that takes, storage (p_floor - p), forms vapour; where vapour is left and
    the pressure rose above the floor, the liquid fills the vapour first and the pressure
    returns towards the floor by what it filled. ``values`` (the pressures) and ``vapour``
    are changed in place; returns the vapour's change (formed less condensed)."""
    raised = np.maximum(floor - values, 0.0)
    values += raised
    formed = storage * raised
    condensed = np.minimum(vapour, storage * np.maximum(values - floor, 0.0))
    values -= np.divide(condensed, storage, out=np.zeros_like(condensed),
                        where=condensed > 0.0)
    change = formed - condensed
    vapour += change
    return change
