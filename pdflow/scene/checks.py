"""Checks of a resolved scene that involve several fields at once, run on the SI scene
before anything is built. What needs the physics of a section (the storage coefficient it
implies) is checked by the module that owns that physics, at build."""

import math

from pdflow.errors import SceneError
from pdflow.scene.schema import shown

def check_combinations(scene):
    """Checks that involve several fields at once."""
    check_grid(scene["domain"], scene["grid"])
    if scene["study"] == "dynamic":
        check_dynamic(scene)
    elif scene["patch_test"] is None:
        raise SceneError("study = patch-test needs a patch_test section")
    if scene["study"] != "patch-test" and scene["patch_test"] is not None:
        raise SceneError(f"patch_test is only used by study = patch-test, not {scene['study']}")


# PETSc's default 32-bit indices count to 2^31 entries, and a field has 2 per point.
MAX_POINTS = 2 ** 30


def check_grid(dom, grid):
    """A grid that fits in memory and indices, at least a family wide, of whole cells."""
    dx = grid["dx"]
    points = dom["width"] / dx * (dom["height"] / dx)
    if not points <= MAX_POINTS:
        raise SceneError(f"domain {dom['width']:g} x {dom['height']:g} m at grid.dx = {dx:g} m "
                         f"has {points:.3g} material points; at most {MAX_POINTS:.3g} are "
                         "supported")
    reach = int(math.floor(grid["m_r"] * (1.0 + 1e-9)))
    for side_name in ("width", "height"):
        extent = dom[side_name]
        if extent < reach * dx * (1.0 - 1e-9):
            raise SceneError(f"domain.{side_name} = {extent:g} m is narrower than the "
                             f"family's reach floor(m_r) dx = {reach * dx:g} m")
        cells = extent / dx
        if abs(cells - round(cells)) > 1e-6 * cells:
            raise SceneError(f"domain.{side_name} = {extent:g} m is not a whole number of "
                             f"grid.dx = {dx:g} m ({cells:.6g} cells)")


def check_dynamic(scene):
    check_time(scene["time"])
    check_output(scene)
    check_tip_bonds(scene)
    check_leak_off(scene)
    check_probes(scene)
    check_results(scene)
    check_flow(scene)
    check_fracture(scene)
    check_loads(scene)


def check_time(time):
    if time is None:
        raise SceneError("study = dynamic needs a time section with dt and t_end")
    if time["dt"] != "auto" and time["dt"] > time["t_end"]:
        raise SceneError(f"time.dt = {time['dt']:g} s is longer than time.t_end = "
                         f"{time['t_end']:g} s: the run would take no step")


# The maps of a field are drawn (with the fracture figures) from its output at these times.
MAP_FIELDS = {"damage_map_times": "damage", "pressure_map_times": "pressure"}


def check_output(scene):
    out, t_end = scene["output"], scene["time"]["t_end"]
    for k, t in enumerate(out["times"]):
        if t > t_end:
            raise SceneError(f"output.times[{k}] = {t:g} s: must lie in [0, t_end = {t_end:g}] s")
    for key, field_name in MAP_FIELDS.items():
        if not out[key]:
            continue
        if field_name not in out["fields"]:
            raise SceneError(f"output.{key} is given, but output.fields does not list "
                             f"{field_name}: the maps are drawn from that output")
        if scene["fracture"] is None:
            raise SceneError(f"output.{key}: the maps are drawn for a scene with a fracture "
                             "section only")
        for t in out[key]:
            if not any(abs(t - s) <= 1e-9 * max(t, 1e-30) for s in out["times"]):
                raise SceneError(f"output.{key}: {t:g} s is not one of output.times "
                                 f"{shown(out['times'])}")


def check_tip_bonds(scene):
    if scene["output"]["tip_bonds"] == 0:
        return
    frac = scene["fracture"]
    if frac is None or frac["initial_crack"] is None:
        raise SceneError(f"output.tip_bonds = {scene['output']['tip_bonds']}: the log is of the "
                         "bonds ahead of fracture.initial_crack's tip; this scene has none "
                         "(set output.tip_bonds = 0)")


def check_leak_off(scene):
    if not scene["output"]["leak_off"]:
        return
    flow = scene["flow"]
    if flow is None or scene["fracture"] is None:
        raise SceneError("output.leak_off = true: the leak-off is of a crack's fluid into the "
                         "rock; this scene needs both a flow and a fracture section (set "
                         "output.leak_off = false)")
    if not 0.0 <= flow["biot"] < 1.0:
        raise SceneError(f"output.leak_off = true needs 0 <= flow.biot < 1 (got "
                         f"{flow['biot']:g}): the leak-off tells the rock's skeleton term "
                         "alpha_r chi_r eps_v from the crack's alpha_f = 1 by their Biot "
                         "coefficients, which are both 1 at biot = 1")


def check_probes(scene):
    dom = scene["domain"]
    first_use = {}
    for k, probe in enumerate(scene["probes"]):
        x, y = probe["at"]
        name = probe["name"]
        if not (0.0 <= x <= dom["width"] and 0.0 <= y <= dom["height"]):
            raise SceneError(f"probes[{k}].at = [{x:g}, {y:g}] m: must lie in the domain "
                             f"[0, {dom['width']:g}] x [0, {dom['height']:g}] m")
        if name in first_use:
            raise SceneError(f"probes[{k}].name = {shown(name)}: already the name of "
                             f"probes[{first_use[name]}]; probe names must be unique")
        first_use[name] = k


def check_results(scene):
    probes = {p["name"]: p for p in scene["probes"]}
    for k, result in enumerate(scene["results"]):
        wanted = result["probes"] if result["type"] == "wave-speed" else \
            [result["displacement_probe"], result["pressure_probe"]]
        for name in wanted:
            if name not in probes:
                raise SceneError(f"results[{k}]: {shown(name)} is not a probe "
                                 f"({', '.join(probes) or 'none defined'})")
        if result["type"] == "wave-speed":
            check_wave_speed(scene, k, [probes[name] for name in wanted])
        else:
            check_consolidation(scene, k, probes)


def check_wave_speed(scene, k, probes):
    """Two probes of one field, far enough apart to read two material points (the speed is
    their distance over the difference of the arrival times)."""
    if len(probes) != 2:
        raise SceneError(f"results[{k}].probes names {len(probes)} probes: a wave speed is "
                         "measured between exactly 2")
    near, far = probes
    if near["field"] != far["field"]:
        raise SceneError(f"results[{k}] (wave-speed): probes {near['name']!r} ({near['field']}) "
                         f"and {far['name']!r} ({far['field']}) must read the same field")
    if math.dist(near["at"], far["at"]) < scene["grid"]["dx"]:
        raise SceneError(f"results[{k}] (wave-speed): probes {near['name']!r} and "
                         f"{far['name']!r} are less than grid.dx apart: they may read one "
                         "material point, and the speed needs a distance")


def check_flow(scene):
    """A pressure needs a fluid; a fluid's sources lie in the domain and its storage fields
    go together (the storage coefficient itself: ``pdflow.flow.properties``)."""
    flow = scene["flow"]
    if flow is None:
        for k, probe in enumerate(scene["probes"]):
            if probe["field"] == "pressure":
                raise SceneError(f"probes[{k}].field = pressure, but the scene has no flow "
                                 "section (it is dry)")
        if "pressure" in scene["output"]["fields"]:
            raise SceneError("output.fields lists pressure, but the scene has no flow section")
        return
    for k, source in enumerate(flow["sources"]):
        x, y = source["at"]
        if not (0.0 <= x <= scene["domain"]["width"] and 0.0 <= y <= scene["domain"]["height"]):
            raise SceneError(f"flow.sources[{k}].at = [{x:g}, {y:g}] m: must lie in the domain "
                             f"[0, {scene['domain']['width']:g}] x "
                             f"[0, {scene['domain']['height']:g}] m")
    check_storage(flow)
    check_coupling_step(scene)
    if flow["cavitation"] == "complementarity" and not math.isfinite(flow["min_pressure"]):
        raise SceneError("flow.cavitation = complementarity needs a floor: set "
                         "flow.min_pressure (Pa, finite, below flow.initial_pressure and "
                         "flow.drained_pressure)")
    for name in ("initial_pressure", "drained_pressure"):
        if not flow["min_pressure"] < flow[name]:
            raise SceneError(f"flow.min_pressure = {flow['min_pressure']:g} Pa must be below "
                             f"flow.{name} = {flow[name]:g} Pa: the fluid would start "
                             "cavitated")


def check_coupling_step(scene):
    """What the implicit coupling does not yet carry is refused, not silently dropped."""
    flow = scene["flow"]
    if flow["coupling_step"] != "implicit":
        if flow["coupling_gamma"] != 0.5:
            raise SceneError(f"flow.coupling_gamma = {flow['coupling_gamma']:g} needs "
                             "flow.coupling_step = implicit: the staggered step has no "
                             "pressure average to damp")
        return
    if flow["coupling"] != "fe":
        raise SceneError(f"flow.coupling_step = implicit needs flow.coupling = fe (got "
                         f"{flow['coupling']}): its system holds Q^T M^-1 Q of the flow row's "
                         "own Q")
    fracture = scene["fracture"]
    if fracture is not None and fracture["volume_coupling"] == "paper":
        raise SceneError("flow.coupling_step = implicit needs fracture.volume_coupling = "
                         "conserved: under paper (Eq. 2.2.3) the flow row drops the coupling the "
                         "momentum row keeps in a crack, so Q^T M^-1 Q would not be symmetric "
                         "and the opening it predicts would not be paid by fluid")


def check_storage(flow):
    given = not math.isnan(flow["storage_value"])
    if flow["storage"] == "given" and not given:
        raise SceneError("flow.storage = given needs flow.storage_value > 0 (1/Pa)")
    if flow["storage"] != "given" and given:
        raise SceneError(f"flow.storage_value is only used with flow.storage = given, not "
                         f"{flow['storage']} (which computes S)")


def check_fracture(scene):
    """Crack lines inside the body; damage needs fracture."""
    fracture, dom = scene["fracture"], scene["domain"]
    wants_damage = "damage" in scene["output"]["fields"] or \
        any(p["field"] == "damage" for p in scene["probes"])
    if fracture is None:
        if wants_damage:
            raise SceneError("damage is asked for (output.fields or probes), but the scene has "
                             "no fracture section")
        return
    for name in ("crack_path", "initial_crack"):
        part = fracture[name]
        if part is not None and not 0.0 < part["y"] < dom["height"]:
            raise SceneError(f"fracture.{name}.y = {part['y']:g} m: must lie inside the "
                             f"domain, in (0, {dom['height']:g}) m")
    crack = fracture["initial_crack"]
    if crack is not None:
        if not crack["from"] < crack["to"]:
            raise SceneError(f"fracture.initial_crack: from = {crack['from']:g} m must be below "
                             f"to = {crack['to']:g} m")
        if not 0.0 < crack["to"] <= dom["width"]:
            raise SceneError(f"fracture.initial_crack.to = {crack['to']:g} m: the crack must end "
                             f"inside the domain, in (0, domain.width = {dom['width']:g}] m")
    if not fracture["c1"] < fracture["c2"]:
        raise SceneError(f"fracture.c1 = {fracture['c1']:g} must be below "
                         f"fracture.c2 = {fracture['c2']:g}")
    if fracture["crack_path"] is None and fracture["initial_crack"] is None:
        raise SceneError("fracture needs a crack_path or an initial_crack: the crack length "
                         "is measured along that line")
    flow = scene["flow"]
    if flow is not None and flow["coupling"] != "fe":
        raise SceneError(f"flow.coupling = {flow['coupling']} cannot carry a crack's fluid: the "
                         "PD pressure term (Eq. 2.14) acts through intact bonds only, so the "
                         "fluid in a crack would not load its faces (alpha_f = 1 and "
                         "fracture.volume_coupling would be ignored); with a fracture section "
                         "use flow.coupling = fe")


def check_loads(scene):
    """Each load acts on a part of the body; a crack-face pressure acts on a crack line."""
    dom = scene["domain"]
    for k, load in enumerate(scene["loads"]):
        if load["type"] == "body-force":
            continue
        if not load["from"] < load["to"]:
            raise SceneError(f"loads[{k}]: from = {load['from']:g} m must be below "
                             f"to = {load['to']:g} m")
        sideways = load["type"] == "traction" and load["side"] in ("left", "right")
        along = "height" if sideways else "width"
        if not (load["from"] < dom[along] and load["to"] > 0.0):
            raise SceneError(f"loads[{k}]: the loaded part [{load['from']:g}, {load['to']:g}] m "
                             f"misses the domain's [0, {dom[along]:g}] m (domain.{along})")
        if load["type"] == "crack-pressure":
            check_crack_pressure(scene, k, load)


def check_crack_pressure(scene, k, load):
    height, fracture = scene["domain"]["height"], scene["fracture"]
    if not 0.0 < load["y"] < height:
        raise SceneError(f"loads[{k}].y = {load['y']:g} m: the crack line must lie inside "
                         f"the domain, in (0, {height:g}) m")
    lines = [fracture[name]["y"] for name in ("initial_crack", "crack_path")
             if fracture is not None and fracture[name] is not None]
    if not any(abs(y - load["y"]) <= 1e-9 * height for y in lines):
        raise SceneError(f"loads[{k}] (crack-pressure) at y = {load['y']:g} m needs a crack "
                         "there: fracture.initial_crack.y or fracture.crack_path.y "
                         f"({', '.join(f'{y:g}' for y in lines) or 'no fracture section'})")


def check_consolidation(scene, k, probes):
    spec = scene["results"][k]
    for key, field_name in (("displacement_probe", "u_y"), ("pressure_probe", "pressure")):
        probe = probes[spec[key]]
        if probe["field"] != field_name:
            raise SceneError(f"results[{k}].{key} = {probe['name']!r} reads {probe['field']}; "
                             f"the exact column is compared with {field_name}")
    tops = [load for load in scene["loads"]
            if load["type"] == "traction" and load["side"] == "top"]
    if len(tops) != 1 or tops[0]["value"][0] != 0.0 or tops[0]["start"] != 0.0:
        raise SceneError(f"results[{k}] (consolidation-error) needs exactly one normal "
                         "traction on the top side starting at t = 0")
    sides = scene["boundaries"]
    if (sides["left"], sides["right"], sides["bottom"]) != ("symmetry",) * 3:
        raise SceneError(f"results[{k}] (consolidation-error) is for a 1D column: "
                         "boundaries left, right and bottom must be symmetry")
