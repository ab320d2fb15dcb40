"""Records that cross a process boundary, each with one owner: a frozen dataclass with a
``SCHEMA`` (name and version), written by its producer and read through the same type by
every consumer.

``to_doc`` gives the JSON document (the schema first, as ``"schema": "hil/1"``); ``from_doc``
builds the typed record back, nested records, lists, tuples, mappings and optionals
included, and raises RecordError, one line, for another schema or version, a missing field
or a field the type does not have (a field renamed by the producer is both). A consumer that
reads a record by key from a dict would instead pass a renamed field over in silence.
"""

from __future__ import annotations

import dataclasses
import json
import types
import typing
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Protocol, TypeVar

from .errors import RecordError

SCHEMA_KEY = "schema"


@dataclass(frozen=True)
class Schema:
    name: str
    version: int

    def __str__(self) -> str:
        return f"{self.name}/{self.version}"


class Record(Protocol):
    SCHEMA: ClassVar[Schema]
    __dataclass_fields__: ClassVar[dict[str, Any]]


R = TypeVar("R", bound=Record)


def to_doc(record: Record) -> dict[str, Any]:
    return {SCHEMA_KEY: str(record.SCHEMA), **dataclasses.asdict(record)}


def from_doc(cls: type[R], doc: object, where: str) -> R:
    """``doc`` as a ``cls``; ``where`` names the source in the error (a file, a line)."""
    if not isinstance(doc, dict):
        raise RecordError(f"{where}: not a {cls.SCHEMA} record")
    found = doc.get(SCHEMA_KEY)
    if found != str(cls.SCHEMA):
        raise RecordError(f"{where}: schema {found!r}, this reader knows {str(cls.SCHEMA)!r}: "
                          f"read it with the version of the project that wrote it")
    return _build(cls, {k: v for k, v in doc.items() if k != SCHEMA_KEY}, where)


def write(record: Record, path: Path) -> None:
    path.write_text(json.dumps(to_doc(record), indent=2) + "\n")


def read(cls: type[R], path: Path) -> R:
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as err:
        raise RecordError(f"{path}: cannot read a {cls.SCHEMA} record ({err})") from None
    return from_doc(cls, doc, str(path))


def check_fields(cls: type, keys: Iterable[str], where: str,
                 open_field: str | None = None) -> None:
    """RecordError, one line, where ``keys`` lack a field of dataclass ``cls`` that has no
    default, or hold one it does not have (a renamed field is both); ``open_field`` takes
    the keys not named, when the type has one."""
    names = [f.name for f in dataclasses.fields(cls) if f.init and f.name != open_field]
    given = set(keys)
    missing = [n for n in names if n not in given and not _has_default(cls, n)]
    unknown = sorted(given - set(names)) if open_field is None else []
    if missing or unknown:
        said = "; ".join(([f"missing {', '.join(missing)}"] if missing else [])
                         + ([f"unknown {', '.join(unknown)}"] if unknown else []))
        raise RecordError(f"{where}: fields {said}: written by another version of its "
                          "producer?")


def fields_of(cls: type, doc: dict[str, Any], where: str) -> dict[str, Any]:
    """The fields of dataclass ``cls`` in ``doc``, each converted to its declared type."""
    check_fields(cls, doc, f"{where}: {cls.__name__}")
    hints = typing.get_type_hints(cls)
    return {n: _value(hints[n], v, f"{where}: {cls.__name__}.{n}") for n, v in doc.items()}


def _build(cls: type[R], doc: dict[str, Any], where: str) -> R:
    return cls(**fields_of(cls, doc, where))


def _has_default(cls: type, name: str) -> bool:
    f = next(f for f in dataclasses.fields(cls) if f.name == name)
    return (f.default is not dataclasses.MISSING
            or f.default_factory is not dataclasses.MISSING)


def _value(hint: Any, value: Any, where: str) -> Any:
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        hint = next(a for a in args if a is not type(None))
        return _value(hint, value, where)
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        if not isinstance(value, dict):
            raise RecordError(f"{where}: expected a {hint.__name__} object, got {value!r}")
        return hint(**fields_of(hint, value, where))
    if origin is list:
        return [_value(args[0], v, where) for v in _seq(value, where)]
    if origin is tuple:
        items = _seq(value, where)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_value(args[0], v, where) for v in items)
        return tuple(_value(a, v, where) for a, v in zip(args, items, strict=True))
    if origin is dict:
        if not isinstance(value, dict):
            raise RecordError(f"{where}: expected a mapping, got {value!r}")
        return {k: _value(args[1], v, where) for k, v in value.items()}
    if hint is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if hint in (int, float, str, bool) and not isinstance(value, hint):
        raise RecordError(f"{where}: expected {hint.__name__}, got {value!r}")
    return value


def _seq(value: Any, where: str) -> list[Any]:
    if not isinstance(value, list | tuple):
        raise RecordError(f"{where}: expected a list, got {value!r}")
    return list(value)
