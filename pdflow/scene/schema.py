"""A small declarative schema for scene files: fields with types, SI units, ranges, choices.

Validation walks a raw scene (nested dicts and lists from YAML) against the schema, fills the
defaults and returns the resolved scene. Every error is one line that names the dotted field,
the value (cut short) and the allowed range or choices; an unknown key suggests the closest
valid name, or the dotted path of a field of that name one level or more further in.
"""

import difflib
import math
import re
import reprlib
from dataclasses import dataclass, field
from typing import Any

from pdflow.errors import SceneError

REQUIRED = object()

# A user's value in a message is cut short: a whole list, a long string or a recursive YAML
# structure must not turn a one-line error into pages.
_SHORT = reprlib.Repr()
_SHORT.maxstring, _SHORT.maxother, _SHORT.maxlong = 60, 60, 40
_SHORT.maxlist = _SHORT.maxtuple = _SHORT.maxdict = 6
_SHORT.maxlevel = 3


def shown(value):
    """A short one-line repr of a user's value for an error message."""
    return _SHORT.repr(value)


def in_unit(unit):
    """' m' for a unit, nothing for a dimensionless '-'."""
    return "" if unit == "-" else f" {unit}"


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

    def bounded(self):
        return self.low != -math.inf or self.high != math.inf

    def describe_range(self):
        left = "(" if self.low_open or self.low == -math.inf else "["
        right = ")" if self.high_open or self.high == math.inf else "]"
        return f"{left}{self.low:g}, {self.high:g}{right}"

    def where_allowed(self):
        """' in (0, inf) m', ' in Pa' or nothing: the interval and unit of a valid value."""
        parts = ([self.describe_range()] if self.bounded() else []) + \
            ([self.unit] if self.unit != "-" else [])
        return f" in {' '.join(parts)}" if parts else ""

    def check(self, value, path):
        kind = "an integer" if self.integer else "a number"
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SceneError(f"{path} = {shown(value)}: must be {kind}{self.where_allowed()}")
        number = as_float(value, path)
        if is_unset(self, number):
            return self.default
        if not math.isfinite(number):
            raise SceneError(f"{path} = {shown(value)}: must be a finite number"
                             f"{self.where_allowed()}")
        if self.integer and not number.is_integer():
            raise SceneError(f"{path} = {shown(value)}: must be an integer{self.where_allowed()}")
        too_low = number < self.low or (self.low_open and number == self.low)
        too_high = number > self.high or (self.high_open and number == self.high)
        if too_low or too_high:
            raise SceneError(f"{path} = {shown(value)}{in_unit(self.unit)}: allowed range is "
                             f"{self.describe_range()}{in_unit(self.unit)}")
        return int(number) if self.integer else number


def as_float(value, path):
    """float(value); a YAML integer too large for a float is a user error, not a crash."""
    try:
        return float(value)
    except OverflowError:
        raise SceneError(f"{path} = {shown(value)}: the number is too large") from None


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
        if is_unset(self, value):
            return value
        if value not in self.choices:
            hint = difflib.get_close_matches(str(value), self.choices, n=1)
            more = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise SceneError(f"{path} = {shown(value)}: must be one of "
                             f"{', '.join(self.choices)}{more}")
        return value


@dataclass(frozen=True)
class Text:
    """A string; with a ``pattern`` (a regular expression described by ``pattern_doc``) the
    whole string must match it."""

    default: Any = REQUIRED
    pattern: str = ""
    pattern_doc: str = ""
    doc: str = ""

    def check(self, value, path):
        if not isinstance(value, str):
            raise SceneError(f"{path} = {shown(value)}: must be a string")
        if self.pattern and not re.fullmatch(self.pattern, value):
            raise SceneError(f"{path} = {shown(value)}: must be {self.pattern_doc}")
        return value


@dataclass(frozen=True)
class Flag:
    """true or false."""

    default: Any = REQUIRED
    doc: str = ""

    def check(self, value, path):
        if not isinstance(value, bool):
            raise SceneError(f"{path} = {shown(value)}: must be true or false")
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
            raise SceneError(f"{path} = {shown(value)}: must be a list of {self.length} numbers"
                             f"{self.item.where_allowed()}")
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
            raise SceneError(f"{path} = {shown(value)}: must be a list (write [] for none)")
        if len(value) < self.min_length:
            raise SceneError(f"{path}: needs at least {self.min_length} entries, has {len(value)}")
        return [validate_node(self.item, v, f"{path}[{k}]") for k, v in enumerate(value)]


@dataclass(frozen=True)
class Section:
    """A mapping of named fields; ``optional`` sections that are absent resolve to None.
    ``missing_hint`` is added to the error when required fields are missing."""

    fields: dict
    optional: bool = False
    missing_hint: str = ""
    doc: str = ""

    @property
    def default(self):
        return None if self.optional else {}

    def check(self, value, path):
        if value is None:
            value = {}
        if not isinstance(value, dict):
            raise SceneError(f"{path or 'scene'} = {shown(value)}: must be a mapping of keys "
                             "to values")
        reject_unknown_keys(value, self.fields, path)
        self.reject_missing_keys(value, path)
        resolved = {}
        for key, node in self.fields.items():
            sub = f"{path}.{key}" if path else key
            if key in value:
                resolved[key] = validate_node(node, value[key], sub)
            elif isinstance(node, Section):
                resolved[key] = None if node.optional else node.check({}, sub)
            else:
                resolved[key] = node.default
        return resolved

    def reject_missing_keys(self, value, path):
        """All the missing required fields in one message, so a user fixes them at once."""
        missing = [key for key, node in self.fields.items() if key not in value
                   and not isinstance(node, Section) and node.default is REQUIRED]
        if not missing:
            return
        hint = f": {self.missing_hint}" if self.missing_hint else ""
        if len(missing) == 1:
            sub = f"{path}.{missing[0]}" if path else missing[0]
            raise SceneError(f"{sub} is required and missing{hint}")
        raise SceneError(f"{path or 'the scene'} is missing the required keys "
                         f"{', '.join(missing)}{hint}")


@dataclass(frozen=True)
class Mapping:
    """Free keys matching ``key_pattern`` (described by ``key_doc``), each a number, a word
    or true/false: options handed on as they are (PETSc options, say)."""

    key_pattern: str
    key_doc: str
    default: Any = field(default_factory=dict)
    doc: str = ""

    def check(self, value, path):
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise SceneError(f"{path} = {shown(value)}: must be a mapping of option names "
                             "to values")
        resolved = {}
        for key, item in value.items():
            if not isinstance(key, str) or not re.fullmatch(self.key_pattern, key):
                raise SceneError(f"{path}: key {shown(key)} must be {self.key_doc}")
            if isinstance(item, float) and not math.isfinite(item):
                raise SceneError(f"{path}.{key} = {shown(item)}: must be a finite number, a "
                                 "word or true/false")
            if not isinstance(item, (bool, int, float, str)):
                raise SceneError(f"{path}.{key} = {shown(item)}: must be a number, a word or "
                                 "true/false")
            resolved[key] = item
        return resolved


@dataclass(frozen=True)
class Tagged:
    """A mapping whose ``type`` key selects one of several sections (loads, probes, ...)."""

    variants: dict
    tag: str = "type"
    doc: str = ""
    default: Any = field(default=REQUIRED)

    def check(self, value, path):
        kinds = ", ".join(self.variants)
        if not isinstance(value, dict):
            raise SceneError(f"{path} = {shown(value)}: must be a mapping with a "
                             f"'{self.tag}' key, one of {kinds}")
        if self.tag not in value:
            raise SceneError(f"{path} has no '{self.tag}' key: give one of {kinds}")
        kind = Choice(tuple(self.variants)).check(value[self.tag], f"{path}.{self.tag}")
        rest = {k: v for k, v in value.items() if k != self.tag}
        return {self.tag: kind, **self.variants[kind].check(rest, path)}


def is_unset(node, value):
    """Whether ``value`` is the unset default of a field that has one: a NaN (not given) or
    an infinite bound of a number, None of a choice. A scene file may leave such a field out
    or write that default (.nan, -.inf, null), as resolved scenes were once written."""
    if isinstance(node, NumberOr):
        return is_unset(node.number, value)
    if isinstance(node, Choice):
        return node.default is None and value is None
    if not isinstance(node, Number) or not isinstance(node.default, float) or \
            math.isfinite(node.default):
        return False
    if isinstance(value, bool) or not isinstance(value, float):
        return False
    return value == node.default or (math.isnan(value) and math.isnan(node.default))


def without_unset(node, value):
    """A resolved ``value`` of ``node`` without the fields at their unset default
    (``is_unset``): what a scene file need not say."""
    if isinstance(node, Tagged) and isinstance(value, dict) and value.get(node.tag) in \
            node.variants:
        return without_unset(node.variants[value[node.tag]], value)
    if isinstance(node, ListOf) and isinstance(value, list):
        return [without_unset(node.item, v) for v in value]
    if isinstance(node, Section) and isinstance(value, dict):
        fields = node.fields
        return {key: without_unset(fields[key], v) if key in fields else v
                for key, v in value.items() if not (key in fields and is_unset(fields[key], v))}
    return value


def validate_node(node, value, path):
    """Check ``value`` against a schema node and return its resolved form."""
    if isinstance(node, Section) and node.optional and value is None:
        return None
    return node.check(value, path)


def reject_unknown_keys(value, fields, path):
    for key in value:
        if key not in fields:
            where = f"in {path}" if path else "at the top level of the scene"
            # a key YAML read as a number, a bool or null is no misspelt name to correct
            meant = likely_meant(key, fields) if isinstance(key, str) else None
            more = f"; did you mean {meant!r}?" if meant else f"; valid keys: {', '.join(fields)}"
            raise SceneError(f"unknown key {shown(key)} {where}{more}")


def likely_meant(key, fields):
    """The field a user most likely meant by an unknown key: a close name among these fields
    or, as a dotted path, in the sections nested in them (a key put one level too high,
    such as ``sources`` for ``flow.sources``); None if nothing is close."""
    nested = sorted(nested_fields(fields), key=lambda item: item[1].count("."))
    places = {}
    for name, dotted in [(name, name) for name in fields] + nested:
        places.setdefault(name, dotted)
    hint = difflib.get_close_matches(key, list(places), n=1)
    return places[hint[0]] if hint else None


def nested_fields(fields, prefix=""):
    """(name, dotted path) of every field of the sections nested in ``fields``."""
    for key, node in fields.items():
        if isinstance(node, Section):
            for name in node.fields:
                yield name, f"{prefix}{key}.{name}"
            yield from nested_fields(node.fields, f"{prefix}{key}.")


def is_index(part):
    """Whether a part of a dotted path is a list index (ASCII digits: int() reads them)."""
    return part.isascii() and part.isdigit()


def lookup_node(root, dotted):
    """The schema node at a dotted path (list indices allowed), for ``--set`` checks."""
    node, path = root, ""
    for part in dotted.split("."):
        path = f"{path}.{part}" if path else part
        if isinstance(node, (ListOf, Vector)) and is_index(part):
            node = node.item
        elif isinstance(node, Section) and part in node.fields:
            node = node.fields[part]
        elif isinstance(node, (Tagged, Mapping)):
            return node
        else:
            names = list(node.fields) if isinstance(node, Section) else []
            hint = difflib.get_close_matches(part, names, n=1, cutoff=0.5)
            more = f"; did you mean {hint[0]!r}?" if hint else ""
            raise SceneError(f"--set {dotted}: no field {path!r} in the scene schema{more}")
    return node
