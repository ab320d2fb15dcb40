"""A small declarative validator for the YAML files: one problem line per bad key.

Each problem reads ``FILE: KEY: VALUE: RULE`` so that a user can fix every problem in one pass.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .errors import ConfigError

MISSING = object()


@dataclass(frozen=True)
class Field:
    kind: str  # "float", "int", "bool", "str", "list", "map"
    default: Any = MISSING
    check: Callable[[Any], str | None] | None = None  # returns the broken rule or None
    nullable: bool = False
    choices: tuple[Any, ...] | None = None


def positive(v: float) -> str | None:
    return None if v > 0 else "must be > 0"


def non_negative(v: float) -> str | None:
    return None if v >= 0 else "must be >= 0"


def negative(v: float) -> str | None:
    return None if v < 0 else "must be < 0"


def between(lo: float, hi: float) -> Callable[[float], str | None]:
    def check(v: float) -> str | None:
        return None if lo <= v <= hi else f"must be within [{lo}, {hi}]"

    return check


Schema = Mapping[str, "Field | Mapping[str, Any]"]


# what each kind must be, in words: "must be an integer"
KIND_TEXT = {"float": "a number", "int": "an integer", "bool": "true or false",
             "str": "a non-empty text", "list": "a list", "map": "a mapping"}


@dataclass
class Checker:
    """Collects problems while walking a document against a schema."""

    source: str
    problems: list[str] = field(default_factory=list)
    _muted: int = 0  # inside a section that is itself wrong: its keys' problems are noise

    def problem(self, key: str, value: Any, rule: str) -> None:
        if self._muted:
            return
        shown = "(missing)" if value is MISSING else repr(value)
        self.problems.append(f"{self.source}: {key}: {shown}: {rule}")

    def walk(self, doc: Any, schema: Schema, prefix: str = "") -> dict[str, Any]:
        if not isinstance(doc, Mapping):
            # one line for the section; the keys it lacks would only repeat it
            where = prefix.rstrip(".") or "(top level)"
            if doc is None and not prefix:
                self.problems.append(f"{self.source}: the file is empty (expected a mapping "
                                     f"of {', '.join(schema)})")
            else:
                self.problem(where, doc, "must be a mapping")
            self._muted += 1
            try:
                return self._walk({}, schema, prefix)
            finally:
                self._muted -= 1
        return self._walk(doc, schema, prefix)

    def walk_list(self, doc: Any, schema: Schema, key: str) -> list[tuple[str, dict[str, Any]]]:
        """A list section (``faults:``, ``road:``): each item walked against ``schema``,
        with where it is (``key[n]``); nothing, and one line, if it is not a list."""
        if doc is None:
            return []
        if not isinstance(doc, list):
            self.problem(key, doc, "must be a list")
            return []
        return [(f"{key}[{n}]", self.walk(item, schema, f"{key}[{n}]."))
                for n, item in enumerate(doc)]

    def _walk(self, doc: Mapping[str, Any], schema: Schema, prefix: str) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key in doc:
            if key not in schema:
                known = ", ".join(sorted(schema))
                self.problem(f"{prefix}{key}", doc[key], f"unknown key (known here: {known})")
        for key, spec in schema.items():
            path = f"{prefix}{key}"
            value = doc.get(key, MISSING)
            if isinstance(spec, Mapping):
                out[key] = (self._walk({}, spec, path + ".") if value is MISSING
                            else self.walk(value, spec, path + "."))
                continue
            out[key] = self.value(path, value, spec)
        return out

    def value(self, path: str, value: Any, spec: Field) -> Any:
        if value is MISSING:
            if spec.default is MISSING:
                self.problem(path, value, "is required")
                return None
            return spec.default
        if value is None:
            if spec.nullable:
                return None
            self.problem(path, value, f"must be {KIND_TEXT[spec.kind]}, not empty")
            return None
        converted, rule = _convert(value, spec.kind)
        if rule is not None:
            self.problem(path, value, rule)
            return None
        if spec.choices is not None and converted not in spec.choices:
            self.problem(path, value, f"must be one of {', '.join(map(str, spec.choices))}")
            return None
        if spec.check is not None:
            rule = spec.check(converted)
            if rule:
                self.problem(path, value, rule)
                return None
        return converted


_TYPES: dict[str, Callable[[Any], bool]] = {
    "float": lambda v: isinstance(v, int | float) and not isinstance(v, bool),
    "int": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "bool": lambda v: isinstance(v, bool),
    "str": lambda v: isinstance(v, str) and bool(v),
    "list": lambda v: isinstance(v, list),
    "map": lambda v: isinstance(v, Mapping),
}


def _convert(value: Any, kind: str) -> tuple[Any, str | None]:
    """The value as ``kind``, or the rule it breaks."""
    if not _TYPES[kind](value):
        return None, f"must be {KIND_TEXT[kind]}"
    if kind == "float":
        v = float(value)
        return (v, None) if math.isfinite(v) else (None, "must be finite")
    return value, None


class _UniqueKeys(yaml.SafeLoader):
    """YAML's safe loader, refusing a key given twice in one mapping: plain YAML keeps the
    last silently, and a config whose second ``name:`` wins unseen is a config nobody
    reviewed."""


def _unique_mapping(loader: _UniqueKeys, node: yaml.MappingNode, deep: bool = False
                    ) -> dict[Any, Any]:
    seen: dict[Any, int] = {}
    for key_node, _value in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"key {key!r} given twice (first at line {seen[key] + 1})",
                key_node.start_mark)
        seen[key] = key_node.start_mark.line
    return loader.construct_mapping(node, deep=deep)


_UniqueKeys.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _unique_mapping)


def read_yaml(path: str | Path) -> Any:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        raise ConfigError(f"{p}: cannot read: {err.strerror or err}") from err
    except UnicodeDecodeError as err:
        raise ConfigError(f"{p}: not UTF-8 text (byte {err.start}): a YAML file is "
                          "expected") from err
    try:
        return yaml.load(text, Loader=_UniqueKeys)  # a safe loader, keys once each
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "somewhere"
        raise ConfigError(f"{p}: {where}: not valid YAML: {getattr(err, 'problem', err)}") from err


# the top-level keys that only a vehicle config has, and only a scenario
VEHICLE_KEYS = frozenset({"vehicle", "preceding", "controller"})
SCENARIO_KEYS = frozenset({"leader", "followers"})


def expect_kind(doc: Any, source: str, kind: str) -> None:
    """One line, not one per key, when a file of the other kind is given: a scenario where a
    vehicle config is expected (``kind="vehicle config"``) or the other way round."""
    if not isinstance(doc, dict):
        return
    keys = set(doc)
    scenario = ", ".join(sorted(keys & SCENARIO_KEYS))
    vehicle = ", ".join(sorted(keys & VEHICLE_KEYS))
    if kind == "vehicle config" and scenario and not vehicle:
        raise ConfigError(f"{source}: a scenario (it has {scenario}), not a vehicle config: "
                          "give a vehicle's file, such as config/vehicle1.yaml, or run the "
                          "scenario with cacc simulate, cacc hil or cacc bench")
    if kind == "scenario" and vehicle and not scenario:
        raise ConfigError(f"{source}: a vehicle config (it has {vehicle}), not a scenario: "
                          "give a scenario, such as paper-5 or config/scenarios/paper-5.yaml, "
                          "or check the file with cacc check-config")
