"""A small declarative schema for scene files: fields with types, SI units, ranges, choices.

Validation walks a raw scene (nested dicts and lists from YAML) against the schema, fills the
defaults and returns the resolved scene. Every error names the dotted field, the value, and
the allowed range or choices; an unknown key suggests the closest valid name.
"""

import difflib
import math
from dataclasses import dataclass, field
from typing import Any

from pdflow.errors import SceneError

REQUIRED = object()


@dataclass(frozen=True)
class Number:
    """A real (or integer) scalar in SI units with an optional allowed interval."""

    default: Any = REQUIRED
    unit: str = "-"
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False
    integer: bool = False
    doc: str = ""

    def describe_range(self):
        if self.low == -math.inf and self.high == math.inf:
            return "any finite number"
        left = "(" if self.low_open or self.low == -math.inf else "["
        right = ")" if self.high_open or self.high == math.inf else "]"
        return f"{left}{self.low:g}, {self.high:g}{right}"

    def check(self, value, path):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SceneError(f"{path} = {value!r}: must be a number in {self.unit}, "
                             f"in {self.describe_range()}")
        if self.integer and int(value) != value:
            raise SceneError(f"{path} = {value!r}: must be an integer in {self.describe_range()}")
        if not math.isfinite(value):
            raise SceneError(f"{path} = {value!r}: must be finite")
        too_low = value < self.low or (self.low_open and value == self.low)
        too_high = value > self.high or (self.high_open and value == self.high)
        if too_low or too_high:
            raise SceneError(f"{path} = {value!r} {self.unit}: allowed range is "
                             f"{self.describe_range()} {self.unit}")
        return int(value) if self.integer else float(value)


@dataclass(frozen=True)
class NumberOr:
    """A number checked by ``number``, or one keyword (such as ``auto``)."""

    number: Number
    word: str
    doc: str = ""

    @property
    def default(self):
        return self.number.default

    def check(self, value, path):
        if value == self.word:
            return value
        try:
            return self.number.check(value, path)
        except SceneError as err:
            raise SceneError(f"{err} or '{self.word}'") from None


@dataclass(frozen=True)
class Choice:
    """One of a fixed set of strings."""

    choices: tuple
    default: Any = REQUIRED
    doc: str = ""

    def check(self, value, path):
        if value not in self.choices:
            hint = difflib.get_close_matches(str(value), self.choices, n=1)
            more = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise SceneError(f"{path} = {value!r}: must be one of {', '.join(self.choices)}{more}")
        return value


@dataclass(frozen=True)
class Text:
    """A free string."""

    default: Any = REQUIRED
    doc: str = ""

    def check(self, value, path):
        if not isinstance(value, str):
            raise SceneError(f"{path} = {value!r}: must be a string")
        return value


@dataclass(frozen=True)
class Flag:
    """true or false."""

    default: Any = REQUIRED
    doc: str = ""

    def check(self, value, path):
        if not isinstance(value, bool):
            raise SceneError(f"{path} = {value!r}: must be true or false")
        return value


@dataclass(frozen=True)
class Vector:
    """A fixed-length list of numbers, each checked by ``item``."""

    length: int
    item: Number
    default: Any = REQUIRED
    doc: str = ""

    def check(self, value, path):
        if not isinstance(value, (list, tuple)) or len(value) != self.length:
            raise SceneError(f"{path} = {value!r}: must be a list of {self.length} numbers "
                             f"in {self.item.unit}")
        return [self.item.check(v, f"{path}[{k}]") for k, v in enumerate(value)]


@dataclass(frozen=True)
class ListOf:
    """A list of items checked by ``item`` (a schema node), possibly empty."""

    item: Any
    default: Any = REQUIRED
    min_length: int = 0
    doc: str = ""

    def check(self, value, path):
        if not isinstance(value, list):
            raise SceneError(f"{path} = {value!r}: must be a list")
        if len(value) < self.min_length:
            raise SceneError(f"{path}: needs at least {self.min_length} entries, has {len(value)}")
        return [validate_node(self.item, v, f"{path}[{k}]") for k, v in enumerate(value)]


@dataclass(frozen=True)
class Section:
    """A mapping of named fields; ``optional`` sections that are absent resolve to None."""

    fields: dict
    optional: bool = False
    doc: str = ""

    @property
    def default(self):
        return None if self.optional else {}

    def check(self, value, path):
        if value is None:
            value = {}
        if not isinstance(value, dict):
            raise SceneError(f"{path or 'scene'} = {value!r}: must be a mapping of keys to values")
        reject_unknown_keys(value, self.fields, path)
        resolved = {}
        for key, node in self.fields.items():
            sub = f"{path}.{key}" if path else key
            if key in value:
                resolved[key] = validate_node(node, value[key], sub)
            elif isinstance(node, Section):
                resolved[key] = None if node.optional else node.check({}, sub)
            elif node.default is REQUIRED:
                raise SceneError(f"{sub} is required and missing")
            else:
                resolved[key] = node.default
        return resolved


@dataclass(frozen=True)
class Tagged:
    """A mapping whose ``type`` key selects one of several sections (loads, probes, ...)."""

    variants: dict
    tag: str = "type"
    doc: str = ""
    default: Any = field(default=REQUIRED)

    def check(self, value, path):
        if not isinstance(value, dict) or self.tag not in value:
            raise SceneError(f"{path}: must be a mapping with a '{self.tag}' key, one of "
                             f"{', '.join(self.variants)}")
        kind = Choice(tuple(self.variants)).check(value[self.tag], f"{path}.{self.tag}")
        rest = {k: v for k, v in value.items() if k != self.tag}
        return {self.tag: kind, **self.variants[kind].check(rest, path)}


def validate_node(node, value, path):
    """Check ``value`` against a schema node and return its resolved form."""
    if isinstance(node, Section) and node.optional and value is None:
        return None
    return node.check(value, path)


def reject_unknown_keys(value, fields, path):
    for key in value:
        if key not in fields:
            where = f"in {path}" if path else "at the top level of the scene"
            hint = difflib.get_close_matches(str(key), list(fields), n=1, cutoff=0.5)
            more = f"; did you mean {hint[0]!r}?" if hint else f"; valid keys: {', '.join(fields)}"
            raise SceneError(f"unknown key {key!r} {where}{more}")


def lookup_node(root, dotted):
    """The schema node at a dotted path (list indices allowed), for ``--set`` checks."""
    node, path = root, ""
    for part in dotted.split("."):
        path = f"{path}.{part}" if path else part
        if isinstance(node, ListOf) and part.isdigit():
            node = node.item
        elif isinstance(node, Section) and part in node.fields:
            node = node.fields[part]
        elif isinstance(node, Tagged):
            return node
        else:
            names = list(node.fields) if isinstance(node, Section) else []
            hint = difflib.get_close_matches(part, names, n=1, cutoff=0.5)
            more = f"; did you mean {hint[0]!r}?" if hint else ""
            raise SceneError(f"--set {dotted}: no field {path!r} in the scene schema{more}")
    return node
