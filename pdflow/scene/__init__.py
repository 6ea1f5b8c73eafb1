"""Scenes: loading a YAML file or a built-in by name, ``--set`` overrides, validation.

``load_scene(name_or_path, overrides)`` returns the resolved scene: a plain nested dict with
every default filled in, checked field by field and for combinations of fields, before
anything is built or written.
"""

import copy
import math
import os
import re
from importlib import resources

import yaml

from pdflow.errors import SceneError
from pdflow.scene.definition import SCENE
from pdflow.scene.schema import lookup_node, validate_node

BUILTIN_PACKAGE = "pdflow.scene.builtin"


class SceneLoader(yaml.SafeLoader):
    """YAML 1.1 reads 1e9 and 10.0e9 as strings (its floats need a sign in the exponent);
    scenes are full of such numbers, so this loader reads them as floats."""


SceneLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$|"
               r"^[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?$|"
               r"^[-+]?[0-9][0-9_]*\.[0-9_]*$|"
               r"^[-+]?\.(?:inf|Inf|INF)$|^\.(?:nan|NaN|NAN)$"),
    list("-+0123456789."))


def parse_yaml(text):
    return yaml.load(text, Loader=SceneLoader)
DEFAULT_SCENE = "consolidation"


def builtin_names():
    """Names of the built-in scenes, sorted."""
    files = resources.files(BUILTIN_PACKAGE).iterdir()
    return sorted(f.name[:-5] for f in files if f.name.endswith(".yaml"))


def read_raw(name_or_path):
    """The raw mapping of a built-in scene or a YAML file; a YAML error is a SceneError."""
    if os.path.exists(name_or_path):
        with open(name_or_path, encoding="utf-8") as f:
            text, origin = f.read(), name_or_path
    elif name_or_path in builtin_names():
        text = resources.files(BUILTIN_PACKAGE).joinpath(f"{name_or_path}.yaml").read_text()
        origin = f"built-in scene {name_or_path}"
    else:
        raise SceneError(f"scene {name_or_path!r} is neither a file nor a built-in scene "
                         f"({', '.join(builtin_names())})")
    try:
        raw = parse_yaml(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or "not valid YAML"
        raise SceneError(f"{origin}: malformed YAML{where}: {problem}") from None
    if not isinstance(raw, dict):
        raise SceneError(f"{origin}: a scene must be a YAML mapping, got {type(raw).__name__}")
    return raw


def parse_override(text):
    """Split ``key.path=value`` and parse the value as a YAML scalar or list."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise SceneError(f"--set {text!r}: expected key.path=value")
    try:
        return key.strip(), parse_yaml(value)
    except yaml.YAMLError:
        raise SceneError(f"--set {text!r}: the value is not valid YAML") from None


def apply_override(raw, key, value):
    """Set a dotted path in the raw scene, creating mappings on the way."""
    lookup_node(SCENE, key)
    parts = key.split(".")
    node = raw
    for depth, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            node = node[list_index(node, part, parts[:depth + 1])]
        else:
            if node.get(part) is None:
                node[part] = {}
            node = node[part]
    last = parts[-1]
    if isinstance(node, list):
        node[list_index(node, last, parts)] = value
    else:
        node[last] = value


def list_index(node, part, parts):
    if not part.isdigit() or int(part) >= len(node):
        raise SceneError(f"--set {'.'.join(parts)}: index {part} is not in a list of "
                         f"{len(node)} entries")
    return int(part)


def load_scene(name_or_path=DEFAULT_SCENE, overrides=()):
    """Resolve a scene: read it, apply ``--set`` overrides, validate it whole."""
    raw = copy.deepcopy(read_raw(name_or_path))
    for text in overrides:
        apply_override(raw, *parse_override(text))
    scene = validate_node(SCENE, raw, "")
    check_combinations(scene)
    return scene


def check_combinations(scene):
    """Checks that involve several fields at once."""
    dom, grid = scene["domain"], scene["grid"]
    reach = int(math.floor(grid["m_r"] * (1.0 + 1e-9)))
    for side_name, extent in (("width", dom["width"]), ("height", dom["height"])):
        if extent < reach * grid["dx"] * (1.0 - 1e-9):
            raise SceneError(f"domain.{side_name} = {extent:g} m is narrower than the "
                             f"family's reach floor(m_r) dx = {reach * grid['dx']:g} m")
        points = extent / grid["dx"]
        if abs(points - round(points)) > 1e-6 * points:
            raise SceneError(f"domain.{side_name} = {extent:g} m is not a whole number of "
                             f"grid.dx = {grid['dx']:g} m ({points:.6g} cells)")
    if scene["study"] == "dynamic":
        check_dynamic(scene)
    elif scene["patch_test"] is None:
        raise SceneError("study = patch-test needs a patch_test section")
    if scene["study"] != "patch-test" and scene["patch_test"] is not None:
        raise SceneError(f"patch_test is only used by study = patch-test, not {scene['study']}")


def check_dynamic(scene):
    if scene["time"] is None:
        raise SceneError("study = dynamic needs a time section with dt and t_end")
    t_end = scene["time"]["t_end"]
    for k, t in enumerate(scene["output"]["times"]):
        if t > t_end:
            raise SceneError(f"output.times[{k}] = {t:g} s: must lie in [0, t_end = {t_end:g}] s")
    for key in ("damage_map_times", "pressure_map_times"):
        for t in scene["output"][key]:
            if not any(abs(t - s) <= 1e-9 * max(t, 1e-30) for s in scene["output"]["times"]):
                raise SceneError(f"output.{key}: {t:g} s is not one of output.times")
    dom = scene["domain"]
    names = []
    for k, probe in enumerate(scene["probes"]):
        x, y = probe["at"]
        if not (0.0 <= x <= dom["width"] and 0.0 <= y <= dom["height"]):
            raise SceneError(f"probes[{k}].at = [{x:g}, {y:g}] m: must lie in the domain "
                             f"[0, {dom['width']:g}] x [0, {dom['height']:g}] m")
        if probe["name"] in names or probe["name"] == "time":
            raise SceneError(f"probes[{k}].name = {probe['name']!r}: names must be unique "
                             "and not 'time'")
        names.append(probe["name"])
    for k, result in enumerate(scene["results"]):
        wanted = result["probes"] if result["type"] == "wave-speed" else \
            [result["displacement_probe"], result["pressure_probe"]]
        for name in wanted:
            if name not in names:
                raise SceneError(f"results[{k}]: {name!r} is not a probe "
                                 f"({', '.join(names) or 'none defined'})")
        if result["type"] == "consolidation-error":
            check_consolidation(scene, k)
    check_flow(scene)
    check_fracture(scene)
    for k, load in enumerate(scene["loads"]):
        if load["type"] == "crack-pressure" and not 0.0 < load["y"] < dom["height"]:
            raise SceneError(f"loads[{k}].y = {load['y']:g} m: the crack line must lie inside "
                             f"the domain, in (0, {dom['height']:g}) m")
        if load["type"] in ("traction", "crack-pressure") and load["from"] >= load["to"]:
            raise SceneError(f"loads[{k}]: from = {load['from']:g} m must be below "
                             f"to = {load['to']:g} m")


def check_flow(scene):
    """A pressure needs a fluid; a fluid needs a positive storage coefficient."""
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
            raise SceneError(f"flow.sources[{k}].at = [{x:g}, {y:g}] m: must lie in the domain")
    if flow["storage"] == "given" and not flow["storage_value"] > 0.0:
        raise SceneError("flow.storage = given needs flow.storage_value > 0 (1/Pa)")
    from pdflow.flow.properties import storage_coefficient
    S = storage_coefficient(flow)
    if not S > 0.0:
        raise SceneError(f"flow.storage = {flow['storage']} gives S = {S:.4g} 1/Pa for "
                         f"biot = {flow['biot']:g}, porosity = {flow['porosity']:g}: it must be "
                         "positive (choose storage: biot, or a given storage_value)")


def check_fracture(scene):
    """Crack lines inside the body; damage needs fracture; crack-face loads need a crack."""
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
    if crack is not None and not (crack["from"] < crack["to"] and crack["to"] <= dom["width"]):
        raise SceneError(f"fracture.initial_crack: from = {crack['from']:g} m must be below "
                         f"to = {crack['to']:g} m <= domain.width = {dom['width']:g} m")
    if not fracture["c1"] < fracture["c2"]:
        raise SceneError(f"fracture.c1 = {fracture['c1']:g} must be below "
                         f"fracture.c2 = {fracture['c2']:g}")
    if fracture["crack_path"] is None and fracture["initial_crack"] is None:
        raise SceneError("fracture needs a crack_path or an initial_crack: the crack length "
                         "is measured along that line")


def check_consolidation(scene, k):
    tops = [load for load in scene["loads"]
            if load["type"] == "traction" and load["side"] == "top"]
    if len(tops) != 1 or tops[0]["value"][0] != 0.0 or tops[0]["start"] != 0.0:
        raise SceneError(f"results[{k}] (consolidation-error) needs exactly one normal "
                         "traction on the top side starting at t = 0")
    sides = scene["boundaries"]
    if (sides["left"], sides["right"], sides["bottom"]) != ("symmetry",) * 3:
        raise SceneError(f"results[{k}] (consolidation-error) is for a 1D column: "
                         "boundaries left, right and bottom must be symmetry")


def dump_scene(scene):
    """The resolved scene as YAML text (infinite bounds written as .inf)."""
    return yaml.safe_dump(scene, sort_keys=False, default_flow_style=None)
