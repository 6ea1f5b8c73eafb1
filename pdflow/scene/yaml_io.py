"""Scene files as YAML: reading a file or a built-in scene by name, parsing it with every
YAML failure as a one-line SceneError, and writing a resolved scene back in a form that
loads again to the same scene (and the same hash)."""

import os
import re
from collections.abc import Hashable
from importlib import resources

import yaml

from pdflow.errors import SceneError
from pdflow.scene.definition import SCENE
from pdflow.scene.schema import shown, without_unset

BUILTIN_PACKAGE = "pdflow.scene.builtin"

# Scenes are a few kB; reading stops well before a wrong path (a log, a device) fills memory.
MAX_SCENE_CHARS = 1_000_000


class SceneLoader(yaml.SafeLoader):
    """YAML 1.1 reads 1e9 and 10.0e9 as strings (its floats need a sign in the exponent);
    scenes are full of such numbers, so this loader reads them as floats. It also refuses a
    key written twice in one mapping (YAML would silently keep the last: a second ``grid:``
    replacing the first), and reports a value the grammar accepts but no constructor can
    build (a date 2001-02-30, an integer of 5000 digits) with its line, as a YAML error."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            self.reject_duplicate_keys(node)
        return super().construct_mapping(node, deep=deep)

    def reject_duplicate_keys(self, node):
        seen = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue              # merged keys may be overridden: that is what << is for
            key = self.construct_object(key_node)
            if not isinstance(key, Hashable):
                continue              # the base constructor reports an unhashable key
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping", node.start_mark,
                    f"found the key {shown(key)} twice", key_node.start_mark)
            seen.add(key)

    def construct_object(self, node, deep=False):
        try:
            return super().construct_object(node, deep=deep)
        # what PyYAML's constructors raise on a value they cannot build (AttributeError for
        # an explicit !!timestamp on a non-date)
        except (ValueError, OverflowError, TypeError, AttributeError) as err:
            raise yaml.constructor.ConstructorError(
                None, None, f"cannot read the value {shown(node.value)} (YAML "
                f"{node.tag.rsplit(':', 1)[-1]}): {err}", node.start_mark) from None


SceneLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$|"
               r"^[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?$|"
               r"^[-+]?[0-9][0-9_]*\.[0-9_]*$|"
               r"^[-+]?\.(?:inf|Inf|INF)$|^\.(?:nan|NaN|NAN)$"),
    list("-+0123456789."))


def parse_yaml(text):
    return yaml.load(text, Loader=SceneLoader)


def parse_user_yaml(text, origin):
    """parse_yaml with every way YAML can fail turned into a one-line SceneError."""
    try:
        return parse_yaml(text)
    except yaml.YAMLError as err:
        raise SceneError(f"{origin}: {describe_yaml_error(err)}") from None
    except RecursionError:
        raise SceneError(f"{origin}: malformed YAML: nested too deeply") from None


def describe_yaml_error(err):
    """'malformed YAML at line 3, column 1: while ..., found ...', on one line."""
    mark = getattr(err, "problem_mark", None)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
    parts = [getattr(err, "context", None), getattr(err, "problem", None)]
    what = ", ".join(part for part in parts if part) or str(err)
    return " ".join(f"malformed YAML{where}: {what}".split())


def builtin_names():
    """Names of the built-in scenes, sorted."""
    files = resources.files(BUILTIN_PACKAGE).iterdir()
    return sorted(f.name[:-5] for f in files if f.name.endswith(".yaml"))


def read_text(name_or_path):
    """(text, origin) of a scene file or a built-in scene; origin names it in messages."""
    if os.path.exists(name_or_path):
        # a file name with a newline in it must not break the one-line message
        origin = name_or_path if name_or_path.isprintable() else repr(name_or_path)
        return read_file(name_or_path, origin), origin
    if name_or_path in builtin_names():
        text = resources.files(BUILTIN_PACKAGE).joinpath(f"{name_or_path}.yaml").read_text()
        return text, f"built-in scene {name_or_path}"
    raise SceneError(f"scene {name_or_path!r} is neither a file nor a built-in scene "
                     f"({', '.join(builtin_names())})")


def read_file(path, origin):
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read(MAX_SCENE_CHARS + 1)
    except UnicodeDecodeError as err:
        raise SceneError(f"{origin}: not UTF-8 text (byte {err.start}: {err.reason}); save "
                         "the scene as UTF-8") from None
    except OSError as err:
        raise SceneError(f"{origin}: cannot read the scene file: {err.strerror}") from None
    if len(text) > MAX_SCENE_CHARS:
        raise SceneError(f"{origin}: longer than {MAX_SCENE_CHARS} characters: not a scene "
                         "file")
    return text


YAML_KINDS = {list: "a list", str: "a string", int: "a number", float: "a number",
              bool: "true or false"}


def read_raw(name_or_path):
    """The raw mapping of a built-in scene or a YAML file; a YAML error is a SceneError."""
    text, origin = read_text(name_or_path)
    raw = parse_user_yaml(text, origin)
    if raw is None:
        raise SceneError(f"{origin}: the scene is empty (no keys, only comments or nothing); "
                         "a scene is a YAML mapping of keys to values")
    if not isinstance(raw, dict):
        kind = YAML_KINDS.get(type(raw), type(raw).__name__)
        raise SceneError(f"{origin}: a scene must be a YAML mapping of keys to values, got "
                         f"{kind}: {shown(raw)}")
    return raw


def dump_scene(scene):
    """The resolved scene as YAML that ``load_scene`` reads back to the same scene: the
    fields at an unset default (a NaN, an infinite bound, None) are left out."""
    return yaml.safe_dump(without_unset(SCENE, scene), sort_keys=False, default_flow_style=None)


def complete_text(scene):
    """The resolved scene as YAML with every field, unset ones too (.nan, -.inf, null): the
    text its hash is of, so that the hashes of earlier runs and checkpoints still match."""
    return yaml.safe_dump(scene, sort_keys=False, default_flow_style=None)
