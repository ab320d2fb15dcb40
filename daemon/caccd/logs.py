"""Structured log lines on stdout (journald keeps them): ``level=... event=... key=value``."""

from __future__ import annotations

import dataclasses
import enum
import logging
import shlex
import sys
import types
import typing
from typing import Any

from cacc.errors import RecordError
from cacc.records import check_fields

LOGGER = logging.getLogger("caccd")


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    text = str(value)
    return f'"{text}"' if (" " in text or "=" in text) else text


def line(**fields: Any) -> str:
    """One ``key=value`` line; values with spaces are quoted, as ``parse`` expects."""
    return " ".join(f"{k}={_fmt(v)}" for k, v in fields.items())


class KeyValueFormatter(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        return line(level=record.levelname, event=record.getMessage(),
                    **getattr(record, "fields", {}))


def setup(level: str) -> logging.Logger:
    handler = logging.StreamHandler(sys.stdout)
    handler.setFormatter(KeyValueFormatter())
    LOGGER.handlers[:] = [handler]
    LOGGER.setLevel(level)
    LOGGER.propagate = False
    return LOGGER


def event(level: int, name: str, **fields: Any) -> None:
    LOGGER.log(level, name, extra={"fields": fields})


def parse(line: str) -> dict[str, str]:
    """The fields of one ``key=value`` line, as written here (quoted values may hold spaces)."""
    try:
        tokens = shlex.split(line)
    except ValueError:  # an unbalanced quote: take what splits plainly
        tokens = line.split()
    return dict(tok.split("=", 1) for tok in tokens if "=" in tok)


# -- typed lines ---------------------------------------------------------------------------
# A record class names its event (``EVENT``), may format fields (``FORMATS``: field ->
# format spec) and may name one dict field that takes every other key (``OPEN``).


def record_fields(ev: Any) -> dict[str, Any]:
    """The line's ``key=value`` fields of ``ev``, formatted as its type says."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(ev):
        value = getattr(ev, f.name)
        if f.name == getattr(ev, "OPEN", None):
            out.update(value)
        elif value is not None:
            spec = getattr(ev, "FORMATS", {}).get(f.name)
            out[f.name] = format(value, spec) if spec else value
    return out


def read_record(line: str, types: dict[str, type[Any]], where: str) -> Any:
    """The record of one line whose event ``types`` names; None for another event. Raises
    RecordError, one line, for a missing, unknown (without ``OPEN``) or mistyped field."""
    kv = parse(line)
    cls = types.get(kv.get("event", ""))
    if cls is None:
        return None
    kv = {k: v for k, v in kv.items() if k not in ("level", "event")}
    return _build(cls, kv, f"{where}: event={cls.EVENT}")


def _build(cls: type[Any], kv: dict[str, str], where: str) -> Any:
    open_field = getattr(cls, "OPEN", None)
    check_fields(cls, kv, where, open_field)
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)} - {open_field}
    known = {k: v for k, v in kv.items() if k in names}
    rest = {k: v for k, v in kv.items() if k not in known}
    values = {k: _value(hints[k], v, f"{where}: {k}") for k, v in known.items()}
    if open_field is not None:
        values[open_field] = rest
    return cls(**values)


def _value(hint: Any, text: str, where: str) -> Any:
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        hint = next(a for a in typing.get_args(hint) if a is not type(None))
    try:
        if hint in (int, float) or (isinstance(hint, type) and issubclass(hint, enum.Enum)):
            return hint(text)  # an enum by its value: a Code is its name
        return text
    except ValueError:
        raise RecordError(f"{where}: {text!r} is not a {hint.__name__}") from None
