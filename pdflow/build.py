"""Build a runnable simulation from a resolved scene: ``build(scene, comm)``.

This is the only place that asks which optional sections a scene has. A dry scene builds no
flow problem, a scene without fracture no bond state and no crack observer, and what is
built is handed on whole: the model, the time step and its bound, the loads, the health
check and the list of observers. Building validates what can only be checked once the
discretisation exists (the stable time step, the flow's undrained stiffening, probe names
against the history's columns) and does no I/O, so a scene that fails here leaves no output
behind.

The module is callable, ``pdflow.build(scene)`` being ``build``, the notebook's verb
(docs/api.md), which shares the module's name.
"""

import math
import sys
import types

import numpy as np

from pdflow import health, observers, parallel
from pdflow.analysis.consolidation import Column
from pdflow.analysis.fracture_exact import rayleigh_speed
from pdflow.coupling import (DamageToFlow, FracturedPoroelastic, ImplicitFracturedPoroelastic,
                             ImplicitPoroelastic, StaggeredPoroelastic)
from pdflow.errors import SceneError
from pdflow.explicit import CentralDifference
from pdflow.flow.domains import FractureFlow, stiffest_mix
from pdflow.flow.problem import FlowProblem
from pdflow.flow.implicit import newmark_weights
from pdflow.flow.properties import check_flow_properties, poro_properties
from pdflow.flow.solver_options import install_flow_options
from pdflow.grid import Grid
from pdflow.loads import Loads
from pdflow.observers import energy
from pdflow.observers.consolidation import ConsolidationError
from pdflow.observers.crack import Crack
from pdflow.observers.crack_opening import CrackOpening, crack_rows
from pdflow.observers.family_coverage import FamilyCoverage
from pdflow.observers.event_maps import EventMaps
from pdflow.observers.field_maps import FieldMaps, maps_wanted
from pdflow.observers.flow_solver import FlowSolver
from pdflow.observers.fluid_lag import FluidLag
from pdflow.observers.fluid_volume import FluidVolume
from pdflow.observers.leak_off import LeakOff
from pdflow.observers.probes import Probes, probes_title
from pdflow.observers.tip_bonds import TipBonds
from pdflow.observers.wave_speed import WaveSpeed
from pdflow.patch_test import PatchTest
from pdflow.peridynamics import fracture, osb
from pdflow.peridynamics.family import make_family
from pdflow.peridynamics.solid import Solid
from pdflow.profiling import Stages
from pdflow.scene.definition import DT_AUTO_FRACTION
from pdflow.simulation import Simulation
from pdflow.stability import stable_step, surface_factor, undrained_stable_step

#: the history's tip speed looks back over this share of the run
TIP_SPEED_WINDOW = 0.02

#: every observer kind, for the history's reserved column names
OBSERVER_KINDS = (Probes, energy.Energy, CrackOpening, Crack, FluidVolume, FluidLag,
                  LeakOff, FlowSolver)


def build(scene, comm=None):
    """The runnable object for the scene's study, on ``comm`` (default: all ranks)."""
    comm = parallel.world() if comm is None else comm
    if scene["study"] == "patch-test":
        grid, family, solid = build_solid(scene, comm)
        return PatchTest(scene, comm, grid, family, solid)
    return build_dynamic(scene, comm)


def material_of(scene):
    m = scene["material"]
    return osb.PlaneStrainMaterial(E=m["E"], nu=m["nu"], rho=m["rho"])


def build_solid(scene, comm):
    """Family, grid and PD solid of a scene; bond state only if the scene has fracture."""
    g = scene["grid"]
    family = make_family(g["dx"], g["m_r"], g["quadrature"])
    grid = Grid.from_scene(comm, scene["domain"], g["dx"], family.ghost_width,
                           g["ranks_along"])
    material = material_of(scene)
    bonds = None
    if scene["fracture"] is not None:
        bonds = fracture.make_bond_state(grid, family, scene["fracture"],
                                         critical_stretch_of(scene, material, family))
    return grid, family, Solid(grid, family, material, scene["boundaries"], bonds)


def critical_stretch_of(scene, material, family, formula=None):
    frac = scene["fracture"]
    return fracture.critical_stretch(frac["G_c"], material, family.horizon,
                                     formula or frac["critical_stretch"])


def build_dynamic(scene, comm):
    flow = scene["flow"]
    if flow is not None:
        check_flow_properties(flow)
        install_flow_options(flow)
    grid, family, solid = build_solid(scene, comm)
    poro = poro_properties(flow) if flow is not None else None
    bound = stable_bound(scene, family, solid.material, poro)
    dt = time_step(scene["time"]["dt"], bound, poro)
    stages = Stages()
    loads = Loads(grid, family, scene["loads"])
    damping = scene["material"]["damping"]
    if poro is None:
        model, flow_problem = CentralDifference(grid, solid, loads, dt, stages, damping), None
    else:
        frac = scene["fracture"]
        implicit = None
        if implicit_coupling(scene):
            weights = newmark_weights(flow["coupling_gamma"])
            implicit = (ImplicitPoroelastic.coupling_factor(
                dt, solid.material.rho, grid.dx, damping, weights[0]), weights)
        flow_problem = FlowProblem(grid, poro, flow, scene["boundaries"], dt,
                                   fractured=frac is not None,
                                   content_form=frac is not None and
                                   frac["volume_coupling"] == "conserved",
                                   implicit=implicit)
        model = poroelastic_model(scene, grid, solid, loads, dt, stages, flow_problem, poro,
                                  damping)
    return Simulation(scene, comm, grid, family, model, dt, bound,
                      health.HealthCheck(comm, grid, health_limits(scene, solid.material),
                                         health.GrowthDetector(onsets=onset_steps(scene, dt))),
                      build_observers(scene, comm, grid, solid, loads, flow_problem, poro,
                                      model),
                      fields_written(scene), stages, initial_velocity(scene, grid))


def implicit_coupling(scene):
    """Whether the scene takes the coupling implicit in the pressure step."""
    return scene["flow"] is not None and scene["flow"]["coupling_step"] == "implicit"


def poroelastic_model(scene, grid, solid, loads, dt, stages, flow_problem, poro, damping):
    """The staggered model (or the implicit coupling's, ``flow.coupling_step``); with
    fracture, damage and opening update the flow's elements."""
    frac, flow = scene["fracture"], scene["flow"]
    implicit = implicit_coupling(scene)
    if frac is None:
        model = ImplicitPoroelastic if implicit else StaggeredPoroelastic
        return model(grid, solid, loads, dt, stages, flow_problem, damping)
    props = FractureFlow(c1=frac["c1"], c2=frac["c2"],
                         permeability_law=frac["permeability_law"],
                         reservoir_permeability=flow["permeability"],
                         reservoir_biot=flow["biot"], reservoir_storage=poro.storage,
                         fluid_storage=1.0 / flow["fluid_bulk_modulus"],
                         viscosity=flow["viscosity"], dx=grid.dx,
                         volume_coupling=frac["volume_coupling"])
    damage_to_flow = DamageToFlow(grid, solid, flow_problem, props, crack_line(frac),
                                  frac["flow_update_every"], damage_band(frac, scene["grid"]))
    model = ImplicitFracturedPoroelastic if implicit else FracturedPoroelastic
    return model(grid, solid, loads, dt, stages, flow_problem, damage_to_flow, damping)


def damage_band(fracture_scene, grid):
    """(y_low, y_high) where bonds can break: a horizon either side of the crack path (a
    bond broken across it is at most a horizon long), or None: anywhere."""
    path = fracture_scene["crack_path"]
    if path is None:
        return None
    delta = grid["dx"] * grid["m_r"]
    return path["y"] - delta, path["y"] + delta


def crack_line(fracture_scene):
    """The line along which the crack is measured (the crack path, else the initial crack)."""
    part = fracture_scene["crack_path"] or fracture_scene["initial_crack"]
    return part["y"]


# -- time step and health ------------------------------------------------------------------

def stable_bound(scene, family, material, poro):
    """The bound for the stiffness the explicit step faces: undrained if saturated (with
    fracture, that of the stiffest reservoir-to-fracture mix of the elements), drained if
    dry or under the implicit coupling, and lowered by the surface modes of the scene's sides
    (stability.surface_factor)."""
    surface = surface_factor(family, material, scene["boundaries"])
    if poro is None or implicit_coupling(scene):
        return stable_step(family, material, surface)
    alpha, storage = poro.biot, poro.storage
    if scene["fracture"] is not None:
        alpha, storage = stiffest_mix(alpha, storage, 1.0 / scene["flow"]["fluid_bulk_modulus"],
                                      scene["fracture"]["volume_coupling"])
    return undrained_stable_step(family, material, alpha, storage, poro.coupling,
                                 surface=surface)


def time_step(requested, bound, poro):
    """The scene's dt, refused above the stable bound; ``auto``: a safe fraction of it."""
    if bound.unconditionally_unstable:
        raise SceneError(
            f"flow.coupling = {poro.coupling} makes the staggered step unstable for any "
            f"dt here: the undrained lattice has modes of negative stiffness (softest/"
            f"stiffest eigenvalue {bound.softest:.3g}), the clash of a non-local "
            f"momentum coupling with the local flow row (paper Remark 1); use "
            f"flow.coupling = fe")
    if requested == "auto":
        return DT_AUTO_FRACTION * bound.dt_critical
    if requested > bound.dt_critical:
        raise SceneError(
            f"time.dt = {requested:.4g} s is above the stable limit "
            f"{bound.dt_critical:.4g} s (2/omega_max of the {bound.stiffness} "
            f"lattice; the paper's delta/c' is {bound.paper_bound:.4g} s): choose dt "
            f"in (0, {bound.dt_critical:.4g}] s, or time.dt = auto")
    return requested


def health_limits(scene, material):
    dom = scene["domain"]
    pressure = pressure_scale(scene, material) if scene["flow"] is not None else None
    return health.limits(math.hypot(dom["width"], dom["height"]), material.p_wave_speed,
                         pressure)


def pressure_scale(scene, material):
    """The largest pressure the scene sets or implies: the skeleton's E and the fluid's
    K_w (a pore pressure far beyond them means strains or fluid volume changes far
    beyond 1), the tractions and crack pressures, a body force over the domain's size,
    and the drained pressure."""
    flow = scene["flow"]
    size = max(scene["domain"]["width"], scene["domain"]["height"])
    values = [material.E, flow["fluid_bulk_modulus"],
              abs(flow["drained_pressure"] - flow["initial_pressure"])]
    for load in scene["loads"]:
        value = float(np.max(np.abs(load["value"])))
        values.append(value * size if load["type"] == "body-force" else value)
    return max(values)


def onset_steps(scene, dt):
    """Steps at which a load or a source switches on: motion may start from rest there,
    growing like a power law (``health.GrowthDetector``)."""
    starts = [load["start"] for load in scene["loads"]]
    if scene["flow"] is not None:
        starts += [source["start"] for source in scene["flow"]["sources"]]
    return [int(np.ceil(s / dt - 1e-9)) for s in starts]


def initial_velocity(scene, grid):
    """v0 at the owned points ([j, i, c]), or None for a body at rest."""
    spec = scene["initial"]["velocity"]
    if spec is None:
        return None
    x, y = grid.owned_coordinates()
    r2 = (x - spec["center"][0]) ** 2 + (y - spec["center"][1]) ** 2
    profile = np.exp(-r2 / spec["width"] ** 2)
    return profile[..., None] * np.asarray(spec["amplitude"])


def fields_written(scene):
    """The fields written at output times (none without output times)."""
    out = scene["output"]
    return list(out["fields"]) if out["times"] else []


# -- observers -----------------------------------------------------------------------------

def build_observers(scene, comm, grid, solid, loads, flow_problem, poro, model=None):
    """The scene's observers, in the order of their history columns."""
    out, flow, frac = scene["output"], scene["flow"], scene["fracture"]
    found = [FamilyCoverage(comm, grid, solid),
             Probes(comm, grid, scene["probes"], probes_title(scene["name"]),
                    observers.reserved_columns(OBSERVER_KINDS))]
    if out["energy"]:
        found.append(energy_observer(scene, comm, grid, loads, model, flow_problem))
    if frac is not None:
        found.append(CrackOpening(comm, grid, crack_rows(crack_line(frac), grid)))
        crack = Crack(comm, grid, solid, crack_line(frac), frac["crack_threshold"],
                      critical_stretch_record(scene, solid), scene["name"], out["times"],
                      TIP_SPEED_WINDOW * scene["time"]["t_end"],
                      rayleigh_speed(solid.material.E, solid.material.nu, solid.material.rho))
        found.append(crack)
        if frac["propagate"]:
            found.append(EventMaps(comm, grid, crack, crack_line(frac)))
        if out["tip_bonds"] > 0:
            found.append(tip_bonds_observer(frac, comm, grid, solid, out["tip_bonds"]))
        maps = maps_wanted(out, fields_written(scene))
        if maps:
            found.append(FieldMaps(grid, maps, crack, crack_line(frac)))
    if flow is not None:
        found.append(FluidVolume(comm, flow_problem.solver.ledger,
                                 frac["volume_coupling"] if frac is not None else "unfractured",
                                 cavitation=np.isfinite(flow["min_pressure"])))
        if frac is not None and np.isfinite(flow["min_pressure"]):
            found.append(FluidLag(comm, grid, flow_problem,
                                  crack_rows(crack_line(frac), grid)))
        if out["leak_off"]:
            found.append(LeakOff(comm, grid, flow_problem, crack_rows(crack_line(frac), grid),
                                 crack, poro.storage, poro.mobility, poro.biot,
                                 solid.material.constrained_modulus))
        found.append(FlowSolver(flow_problem.solver))
    for spec in scene["results"]:
        found.append(result_observer(scene, spec, grid, solid.material, poro))
    return found


def tip_bonds_observer(frac, comm, grid, solid, columns):
    """The bond log ahead of the initial crack's right tip (on the crack line)."""
    return TipBonds(comm, grid, solid, crack_line(frac), frac["initial_crack"]["to"], columns)


def energy_observer(scene, comm, grid, loads, model=None, flow_problem=None):
    """The energy observer; a coupled run (fe coupling) has its model and flow solver
    account their power terms from the first step."""
    flow = scene["flow"]
    loaded = bool(scene["loads"])
    # the loads' work is sum V b . u only for constant loads acting from t = 0
    from_start = loaded and all(load["start"] <= 0.0 and load["ramp"] == 0.0
                                for load in scene["loads"])
    fluid_driven = flow is not None and bool(
        flow["sources"] or flow["drained_pressure"] != flow["initial_pressure"])
    kind, note = energy.measure(loaded=loaded, saturated=flow is not None,
                                fluid_driven=fluid_driven, loads_from_start=from_start,
                                fractured=scene["fracture"] is not None,
                                damped=scene["material"]["damping"] > 0.0,
                                coupling=None if flow is None else flow["coupling"])
    powers = None
    if kind == "coupled" and model is not None:
        model.track_power()
        flow_problem.solver.track_power()
        powers = (model.power, flow_problem.solver.power)
    frac = scene["fracture"]
    return energy.Energy(comm, grid, kind, note, loads if from_start else None, powers,
                         None if frac is None else frac["G_c"])


def critical_stretch_record(scene, solid):
    material, family = solid.material, solid.family
    return {"used": solid.bonds.critical_stretch,
            "formula": scene["fracture"]["critical_stretch"],
            "consistent": critical_stretch_of(scene, material, family, "consistent"),
            "printed": critical_stretch_of(scene, material, family, "printed")}


def result_observer(scene, spec, grid, material, poro):
    """The observer of one entry of the scene's ``results``."""
    if spec["type"] == "wave-speed":
        probe = {p["name"]: p for p in scene["probes"]}
        near, far = spec["probes"][:2]
        distance = float(np.hypot(*np.subtract(probe[far]["at"], probe[near]["at"])))
        return WaveSpeed(near, far, distance, material.p_wave_speed)
    return consolidation_error(scene, spec, grid.dx, grid.ny, material, poro)


def consolidation_error(scene, spec, dx, ny, material, poro):
    """The consolidation-error observer of ``spec`` on a grid of spacing dx and ny rows."""
    probe = {p["name"]: p for p in scene["probes"]}
    heights = {key: (name, probe_height(probe[name], dx, ny))
               for key, name in (("u_top", spec["displacement_probe"]),
                                 ("p_bottom", spec["pressure_probe"]))}
    return ConsolidationError(exact_column(scene, material, poro), heights, spec["inversion"],
                              scene["name"])


def consolidation_errors(scene, dx, ny):
    """The scene's consolidation-error observers without the grid they ran on, for a
    finished run's figure drawn again (``pdflow.run_figures``)."""
    flow = scene["flow"]
    poro = poro_properties(flow) if flow is not None else None
    return [consolidation_error(scene, spec, dx, ny, material_of(scene), poro)
            for spec in scene["results"] if spec["type"] == "consolidation-error"]


def probe_height(probe, dx, ny):
    """y of the material point a probe reads (the exact solution is taken there)."""
    j = min(max(int(np.floor(probe["at"][1] / dx)), 0), ny - 1)
    return (j + 0.5) * dx


def exact_column(scene, material, poro):
    """The u-p column of the scene's parameters (a dry scene: alpha = 0)."""
    top = next(load for load in scene["loads"] if load["side"] == "top")
    alpha, S, mobility = (0.0, 1.0, 0.0) if poro is None else \
        (poro.biot, poro.storage, poro.mobility)
    return Column(L=scene["domain"]["height"], E_c=material.constrained_modulus, alpha=alpha,
                  S=S, rho=material.rho, mobility=mobility, P_s=-top["value"][1])


class CallableModule(types.ModuleType):
    """This module, which called is ``build`` (the module docstring)."""

    def __call__(self, scene, comm=None):
        return build(scene, comm)


sys.modules[__name__].__class__ = CallableModule
