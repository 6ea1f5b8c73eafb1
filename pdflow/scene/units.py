"""Unit systems of a scene: ``units: SI`` (the default) or ``units: mm-ms-MPa``.

Design: a scene in another consistent system is converted to SI when it is loaded, here and
nowhere else. The physics of pdflow is unit-agnostic (every formula is a consistent-units
identity), so it could run in scaled numbers; but what surrounds it is written in SI: the
validation ranges and plausibility limits of ``definition.py`` (E at most a thousand times
diamond, permeability at most 1 m^2), the combination checks and their messages, the
stable-step report, the outputs (history, fields, summary, plots with their axis labels).
Converting on load keeps all of that right with one table, and a new field needs one line
here (``tests/test_units.py`` fails until it has it). The resolved scene is the SI scene
(``units: SI``), so ``show`` and the ``scene.yaml`` of a run can be run again as they are.

Validation happens twice. First in the scene's own units, against the schema with every
bound and unit name converted (``schema_in``): a bad value is reported as the user wrote
it, e.g. ``material.E = 2000000000.0 MPa: allowed range is (0, 1e+09] MPa``. Then each
converted number is checked against the SI range (the authoritative check, which also
catches a value that overflows or underflows in the conversion), and the combination checks
run on the SI scene; their messages give SI values with SI units and say that the scene
was converted.

Exact conversion: the factors are powers of ten, so each number is converted in decimal
arithmetic on its shortest round-trip repr (``Decimal(repr(x)) * factor``) and rounded to a
float once. 254.4231 MPa becomes exactly the float of 254.4231e6 Pa: a scaled scene written
from the same decimal values as an SI scene resolves to the same floats, bit for bit, and
runs to the same answer. ``express`` converts the other way, for the check that the
numerical core has no hidden SI constant (a resolved scene expressed in mm-ms-MPa, built
and run as it is; its outputs are then in mm-ms-MPa although messages and plot labels still
say m, s, Pa).

mm-ms-MPa. Base units: length 1 mm = 1e-3 m, time 1 ms = 1e-3 s, stress 1 MPa = 1e6 Pa.
Mass is derived, M = stress L T^2 (force = stress L^2 = 1 N; acceleration 1 mm/ms^2 =
1e3 m/s^2; mass = 1 N / (1e3 m/s^2) = 1 g). Every field of the schema, its dimension
(exponents of length, time, stress) and unit:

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
Dimensionless fields (nu, biot, porosity, theta, m_r, thresholds, strains), step counts and
``output.progress_every`` (seconds of wall time, not of the simulated clock) do not scale.

Absolute constants in pdflow, looked for so that running in other units is safe (a new one
should be added here). None changes the answer with the units:
- flow KSP (``flow.theta``): rtol 1e-10 and divtol 1e5 are relative; PETSc's atol 1e-50 is
  absolute, in pressure units once the system is divided by its mean diagonal, and would
  only act on a right-hand side below ~1e-40 (Pa or MPa), i.e. never for a real pressure.
  The division by the mean diagonal is itself the fix for a hidden SI constant: the SI
  entries (~1e-17) are below the absolute zero-pivot tolerances of PETSc's ICC/ILU.
- health limits (``simulation.DynamicRun.health``): dimensioned, the domain's diagonal for
  the displacement and the P-wave speed for the velocity.
- stable step (``stability``): from the scene's moduli and density; the finite-difference
  amplitude is 1e-9 dx, the growing-mode test a ratio of eigenvalues (-1e-9).
- fracture: the fracture permeability is floored at the reservoir's k, not at a number;
  the critical stretch comes from G_c, the moduli and the horizon (relative quadrature).
- relative or counting tolerances: 1e-9 of t_end/dt (steps), of m_r (family reach), 1e-12
  of m_r (traction layer), 1e-6 of a cell (whole cells); the exact column's Laplace
  inversion takes its period and damping from the time window (relative error 1e-8).
- wall time, not the simulated clock: the progress-rate guard 1e-12 s.
- SI on purpose, applied to the SI scene only: the validation ranges (``STIFFEST`` = 1e15 Pa,
  permeability <= 1 m^2) and the 1e-30 s floor of the map-time match; and the unit labels
  of messages and plots (m, s, Pa), right because outputs are in SI.
"""

import dataclasses
import functools
import math
from decimal import Decimal

from pdflow.errors import SceneError
from pdflow.scene.schema import ListOf, Number, NumberOr, Section, Tagged, Vector, validate_node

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


DIMENSIONS = {
    "none": dimension(0, 0, 0, "-", "-"),
    "steps": dimension(0, 0, 0, "steps", "steps"),
    "wall time": dimension(0, 0, 0, "s of wall time", "s of wall time"),
    "length": dimension(1, 0, 0, "m", "mm"),
    "time": dimension(0, 1, 0, "s", "ms"),
    "stress": dimension(0, 0, 1, "Pa", "MPa"),
    "density": dimension(-2, 2, 1, "kg/m^3", "g/mm^3"),
    "velocity": dimension(1, -1, 0, "m/s", "mm/ms"),
    "body force": dimension(-1, 0, 1, "N/m^3", "N/mm^3"),
    "permeability": dimension(2, 0, 0, "m^2", "mm^2"),
    "viscosity": dimension(0, 1, 1, "Pa s", "MPa ms"),
    "compliance": dimension(0, 0, -1, "1/Pa", "1/MPa"),
    "fracture energy": dimension(1, 0, 1, "J/m^2", "N/mm"),
    "source rate": dimension(2, -1, 0, "m^2/s", "mm^2/ms"),
}

# The dimension of every number of the scene schema, by its path: section keys joined by
# dots, [] for a list entry, [variant] for an entry of a tagged list (a vector's entries
# share its dimension).
FIELD_DIMENSIONS = {
    "domain.width": "length",
    "domain.height": "length",
    "grid.dx": "length",
    "grid.m_r": "none",
    "material.E": "stress",
    "material.nu": "none",
    "material.rho": "density",
    "flow.biot": "none",
    "flow.porosity": "none",
    "flow.grain_bulk_modulus": "stress",
    "flow.fluid_bulk_modulus": "stress",
    "flow.storage_value": "compliance",
    "flow.permeability": "permeability",
    "flow.viscosity": "viscosity",
    "flow.theta": "none",
    "flow.drained_pressure": "stress",
    "flow.sources[].at": "length",
    "flow.sources[].rate": "source rate",
    "flow.sources[].start": "time",
    "fracture.G_c": "fracture energy",
    "fracture.crack_path.y": "length",
    "fracture.initial_crack.y": "length",
    "fracture.initial_crack.from": "length",
    "fracture.initial_crack.to": "length",
    "fracture.crack_threshold": "none",
    "fracture.c1": "none",
    "fracture.c2": "none",
    "fracture.flow_update_every": "steps",
    "loads[traction].value": "stress",
    "loads[traction].start": "time",
    "loads[traction].from": "length",
    "loads[traction].to": "length",
    "loads[body-force].value": "body force",
    "loads[body-force].start": "time",
    "loads[crack-pressure].y": "length",
    "loads[crack-pressure].value": "stress",
    "loads[crack-pressure].from": "length",
    "loads[crack-pressure].to": "length",
    "loads[crack-pressure].start": "time",
    "initial.velocity.amplitude": "velocity",
    "initial.velocity.center": "length",
    "initial.velocity.width": "length",
    "time.dt": "time",
    "time.t_end": "time",
    "output.times[]": "time",
    "output.damage_map_times[]": "time",
    "output.pressure_map_times[]": "time",
    "output.history_every": "steps",
    "output.check_every": "steps",
    "output.progress_every": "wall time",
    "output.checkpoint_every": "steps",
    "probes[].at": "length",
    "patch_test.strains.isotropic": "none",
    "patch_test.strains.uniaxial": "none",
    "patch_test.strains.shear": "none",
}


def field_dimension(path):
    """The Dimension of the schema number at ``path`` (a KeyError names a forgotten one)."""
    return DIMENSIONS[FIELD_DIMENSIONS[path]]


# --------------------------------------------------------------------------------------
# Walking the schema
# --------------------------------------------------------------------------------------

def child_path(path, key):
    return f"{path}.{key}" if path else key


def variant_path(path, variant):
    """loads[] -> loads[traction]: the entries of a tagged list, variant by variant."""
    return f"{path[:-2]}[{variant}]" if path.endswith("[]") else f"{path}[{variant}]"


def numbers(node, path=""):
    """(path, Number) of every number in a schema, in the paths of FIELD_DIMENSIONS."""
    if isinstance(node, Number):
        yield path, node
    elif isinstance(node, NumberOr):
        yield path, node.number
    elif isinstance(node, Vector):
        yield path, node.item
    elif isinstance(node, ListOf):
        yield from numbers(node.item, f"{path}[]")
    elif isinstance(node, Tagged):
        for variant, section in node.variants.items():
            yield from numbers(section, variant_path(path, variant))
    elif isinstance(node, Section):
        for key, sub in node.fields.items():
            yield from numbers(sub, child_path(path, key))


def map_numbers(node, value, convert, path="", where=""):
    """``value`` (resolved against ``node``) with every number x replaced by
    ``convert(x, number, dimension, where)``: ``number`` its schema node, ``where`` its
    place as messages name it (loads[0].value[1]); words (dt = auto), strings and absent
    sections are kept."""
    if value is None or isinstance(value, (str, bool)):
        return value
    if isinstance(node, Number):
        return convert(value, node, field_dimension(path), where)
    if isinstance(node, NumberOr):
        return map_numbers(node.number, value, convert, path, where)
    if isinstance(node, Vector):
        return [map_numbers(node.item, v, convert, path, f"{where}[{k}]")
                for k, v in enumerate(value)]
    if isinstance(node, ListOf):
        return [map_numbers(node.item, v, convert, f"{path}[]", f"{where}[{k}]")
                for k, v in enumerate(value)]
    if isinstance(node, Tagged):
        tag = node.tag
        section = node.variants[value[tag]]
        rest = map_numbers(section, {k: v for k, v in value.items() if k != tag}, convert,
                           variant_path(path, value[tag]), where)
        return {tag: value[tag], **rest}
    if isinstance(node, Section):
        return {key: map_numbers(node.fields[key], v, convert, child_path(path, key),
                                 child_path(where, key)) if key in node.fields else v
                for key, v in value.items()}
    return value


def scaled(x, factor):
    """x * factor in decimal on x's shortest repr, rounded once (module docstring); 0,
    infinities, NaN and unit factors are kept as they are (an integer stays an integer)."""
    if factor == 1 or x == 0 or not math.isfinite(x):
        return x
    return float(Decimal(repr(float(x))) * factor)


# --------------------------------------------------------------------------------------
# The schema in a system's units, and the conversions
# --------------------------------------------------------------------------------------

def number_in(number, dim, system):
    """A Number whose bounds, default and unit name are in ``system``'s units."""
    inverse = 1 / dim.factor(system)

    def bound(x):
        return x if isinstance(x, bool) or not isinstance(x, (int, float)) else \
            scaled(x, inverse)
    default = number.default
    if isinstance(default, (int, float)) and not isinstance(default, bool):
        default = bound(default)
    return dataclasses.replace(number, unit=dim.names[system], low=bound(number.low),
                               high=bound(number.high), default=default)


def rescaled_node(node, path, system):
    """A copy of the schema node with every number in ``system``'s units."""
    if isinstance(node, Number):
        return number_in(node, field_dimension(path), system)
    if isinstance(node, NumberOr):
        return dataclasses.replace(node, number=rescaled_node(node.number, path, system))
    if isinstance(node, Vector):
        return dataclasses.replace(node, item=rescaled_node(node.item, path, system))
    if isinstance(node, ListOf):
        return dataclasses.replace(node, item=rescaled_node(node.item, f"{path}[]", system))
    if isinstance(node, Tagged):
        return dataclasses.replace(node, variants={
            variant: rescaled_node(section, variant_path(path, variant), system)
            for variant, section in node.variants.items()})
    if isinstance(node, Section):
        return dataclasses.replace(node, fields={
            key: rescaled_node(sub, child_path(path, key), system)
            for key, sub in node.fields.items()})
    return node


@functools.lru_cache(maxsize=None)
def schema_in(system):
    """The scene schema with its ranges, defaults and unit names in ``system``'s units."""
    from pdflow.scene.definition import SCENE
    return SCENE if system == "SI" else rescaled_node(SCENE, "", system)


def to_si(scene, system):
    """A scene resolved in ``system``'s units, converted to SI (labelled ``units: SI``).

    Each converted number is checked against the SI schema, the authoritative ranges: a
    value inside the range in scene units can still overflow to inf or underflow to 0 in
    SI, or round across a bound. Non-finite numbers are defaults (NaN: not given; +-inf:
    unbounded) and are kept."""
    from pdflow.scene.definition import SCENE

    def convert(x, number, dim, where):
        if not math.isfinite(x):
            return x
        return number.check(scaled(x, dim.factor(system)), where)
    converted = map_numbers(SCENE, scene, convert)
    converted["units"] = "SI"
    return converted


def express(scene, system):
    """A resolved SI scene with its numbers in ``system``'s units (labelled so): for
    running the numerical core in scaled numbers (module docstring). Not for ``build``
    outside tests: its messages and outputs would carry SI labels on scaled values."""
    from pdflow.scene.definition import SCENE
    expressed = map_numbers(SCENE, scene,
                            lambda x, number, dim, where: scaled(x, 1 / dim.factor(system)))
    expressed["units"] = system
    return expressed


def system_of(raw):
    """The unit system a raw scene declares (checked like any field)."""
    from pdflow.scene.definition import SCENE
    node = SCENE.fields["units"]
    return node.check(raw["units"], "units") if "units" in raw else node.default


def converted_note(err, system):
    """A SceneError about the SI form of a scene written in ``system``, saying so."""
    return SceneError(f"{err} (in SI: the scene's {system} values are converted to SI on "
                      "load)")


def resolve(raw):
    """Validate a raw scene in its own units and return it resolved, in SI."""
    system = system_of(raw)
    scene = validate_node(schema_in(system), raw, "")
    if system == "SI":
        return scene
    try:
        return to_si(scene, system)
    except SceneError as err:
        raise converted_note(err, system) from None
