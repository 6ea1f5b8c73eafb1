"""Unit systems of a scene, and the dimension of each unit the schema writes.

Each number of the schema (``definition.py``) states its SI unit, and that name alone gives
its dimension here (``DIMENSIONS``): a unit is written once, in the field.

mm-ms-MPa. Base units: length 1 mm = 1e-3 m, time 1 ms = 1e-3 s, stress 1 MPa = 1e6 Pa.
Mass is derived, M = stress L T^2 (force = stress L^2 = 1 N; acceleration 1 mm/ms^2 =
1e3 m/s^2; mass = 1 N / (1e3 m/s^2) = 1 g). Every unit of the schema, its dimension
(exponents of length, time, stress) and its name in each system:

    quantity              dimension      SI        mm-ms-MPa          1 scene unit in SI
    length, coordinate    L              m         mm                 1e-3 m
    time                  T              s         ms                 1e-3 s
    stress, modulus       S              Pa        MPa                1e6 Pa
    density               S T^2 L^-2     kg/m^3    g/mm^3             1e6 kg/m^3
    velocity              L T^-1         m/s       mm/ms              1 m/s
    body force density    S L^-1         N/m^3     N/mm^3 (MPa/mm)    1e9 N/m^3
    permeability k        L^2            m^2       mm^2               1e-6 m^2
    viscosity mu          S T            Pa s      MPa ms             1e3 Pa s
    storage, 1/modulus    S^-1           1/Pa      1/MPa              1e-6 1/Pa
    fracture energy G_c   S L            J/m^2     N/mm (MPa mm)      1e3 J/m^2
    source rate (2D)      L^2 T^-1       m^2/s     mm^2/ms            1e-3 m^2/s

and, not fields but derived in the model: mobility k/mu (L^2 S^-1 T^-1) 1 mm^2/(MPa ms) =
1e-9 m^2/(Pa s); force per unit thickness (S L) 1 N/mm = 1e3 N/m; energy per unit
thickness (S L^2, the history's energies) 1 MPa mm^2 = 1 J/m; acceleration 1e3 m/s^2.
Dimensionless fields (unit ``-``: nu, biot, porosity, theta, m_r, thresholds, strains), step
counts (``steps``) and ``output.progress_every`` (``s of wall time``, not of the simulated
clock) do not scale.
"""

import dataclasses
from decimal import Decimal

# Size of each base unit in SI, exactly (decimal).
SYSTEMS = {
    "SI": {"length": Decimal(1), "time": Decimal(1), "stress": Decimal(1)},
    "mm-ms-MPa": {"length": Decimal("1e-3"), "time": Decimal("1e-3"),
                  "stress": Decimal("1e6")},
}


@dataclasses.dataclass(frozen=True)
class Dimension:
    """A kind of quantity: exponents of length, time and stress, and its unit's name in
    each system (the SI name is the one the schema writes)."""

    length: int
    time: int
    stress: int
    names: dict

    def factor(self, system):
        """The size of this dimension's unit of ``system`` in SI, exactly."""
        base = SYSTEMS[system]
        return (base["length"] ** self.length * base["time"] ** self.time
                * base["stress"] ** self.stress)


def dimension(length, time, stress, si, scaled):
    return Dimension(length, time, stress, {"SI": si, "mm-ms-MPa": scaled})


# The dimension of each SI unit name the schema writes, by that name.
DIMENSIONS = {dim.names["SI"]: dim for dim in (
    dimension(0, 0, 0, "-", "-"),
    dimension(0, 0, 0, "steps", "steps"),
    dimension(0, 0, 0, "columns", "columns"),
    dimension(0, 0, 0, "s of wall time", "s of wall time"),
    dimension(1, 0, 0, "m", "mm"),
    dimension(0, 1, 0, "s", "ms"),
    dimension(0, 0, 1, "Pa", "MPa"),
    dimension(-2, 2, 1, "kg/m^3", "g/mm^3"),
    dimension(1, -1, 0, "m/s", "mm/ms"),
    dimension(-1, 0, 1, "N/m^3", "N/mm^3"),
    dimension(2, 0, 0, "m^2", "mm^2"),
    dimension(0, 1, 1, "Pa s", "MPa ms"),
    dimension(0, 0, -1, "1/Pa", "1/MPa"),
    dimension(1, 0, 1, "J/m^2", "N/mm"),
    dimension(2, -1, 0, "m^2/s", "mm^2/ms"),
    dimension(0, -1, 0, "1/s", "1/ms"),
)}


def unit_dimension(unit):
    """The Dimension of an SI unit name of the schema; a name not in ``DIMENSIONS`` is a
    programming error, raised at once rather than converted by a guess."""
    try:
        return DIMENSIONS[unit]
    except KeyError:
        raise KeyError(f"the schema unit {unit!r} has no dimension: add it to "
                       "pdflow.scene.systems.DIMENSIONS") from None
