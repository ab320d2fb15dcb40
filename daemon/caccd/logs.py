"""Structured log lines on stdout (journald keeps them): ``level=... event=... key=value``."""

from __future__ import annotations

import logging
import shlex
import sys
from typing import Any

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
