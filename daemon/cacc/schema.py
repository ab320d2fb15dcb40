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


@dataclass
class Checker:
    """Collects problems while walking a document against a schema."""

    source: str
    problems: list[str] = field(default_factory=list)

    def problem(self, key: str, value: Any, rule: str) -> None:
        shown = "(missing)" if value is MISSING else repr(value)
        self.problems.append(f"{self.source}: {key}: {shown}: {rule}")

    def walk(self, doc: Any, schema: Schema, prefix: str = "") -> dict[str, Any]:
        out: dict[str, Any] = {}
        if not isinstance(doc, Mapping):
            self.problem(prefix or "(top level)", doc, "must be a mapping")
            doc = {}
        for key in doc:
            if key not in schema:
                known = ", ".join(sorted(schema))
                self.problem(f"{prefix}{key}", doc[key], f"unknown key (known here: {known})")
        for key, spec in schema.items():
            path = f"{prefix}{key}"
            value = doc.get(key, MISSING)
            if isinstance(spec, Mapping):
                out[key] = self.walk({} if value is MISSING else value, spec, path + ".")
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
            self.problem(path, value, f"must be a {spec.kind}, not empty")
            return None
        converted = _convert(value, spec.kind)
        if converted is MISSING:
            self.problem(path, value, f"must be a {spec.kind}")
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


def _convert(value: Any, kind: str) -> Any:
    if kind == "float":
        if isinstance(value, bool) or not isinstance(value, int | float):
            return MISSING
        v = float(value)
        return v if math.isfinite(v) else MISSING
    if kind == "int":
        return value if isinstance(value, int) and not isinstance(value, bool) else MISSING
    if kind == "bool":
        return value if isinstance(value, bool) else MISSING
    if kind == "str":
        return value if isinstance(value, str) and value else MISSING
    if kind == "list":
        return value if isinstance(value, list) else MISSING
    if kind == "map":
        return value if isinstance(value, Mapping) else MISSING
    raise AssertionError(kind)


def read_yaml(path: str | Path) -> Any:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        raise ConfigError(f"{p}: cannot read: {err.strerror or err}") from err
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "somewhere"
        raise ConfigError(f"{p}: {where}: not valid YAML: {getattr(err, 'problem', err)}") from err
