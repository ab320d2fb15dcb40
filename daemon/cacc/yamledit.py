"""Setting values in a YAML config file in place: the user's comments, order and layout
stay; only the named keys' values change (``cacc identify --write``, ``cacc tune --write``)."""

from __future__ import annotations

import re
from pathlib import Path

from .errors import ConfigError

_LINE = re.compile(r"^(?P<lead>\s+(?P<key>[A-Za-z_][\w]*):\s*)(?P<value>[^#\s]+)(?P<rest>.*)$")


def set_values(path: Path, values: dict[str, dict[str, str]]) -> str:
    """Write ``values`` ({section: {key: text}}) into ``path``; return the old text. Every
    key must already be there, as ``key: value`` one level inside its top-level section."""
    old = path.read_text(encoding="utf-8")
    lines = old.splitlines(keepends=True)
    section: str | None = None
    done: set[tuple[str, str]] = set()
    for n, line in enumerate(lines):
        if line.strip() and not line[0].isspace() and not line.lstrip().startswith("#"):
            section = line.split(":", 1)[0].strip()
            continue
        m = _LINE.match(line.rstrip("\n"))
        if m is None or section not in values or (section, m["key"]) in done:
            continue
        new = values[section].get(m["key"])
        if new is not None:
            lines[n] = f"{m['lead']}{new}{_realign(m['value'], new, m['rest'])}\n"
            done.add((section, m["key"]))
    missing = [f"{s}.{k}" for s, keys in values.items() for k in keys if (s, k) not in done]
    if missing:
        raise ConfigError(f"{path}: no {', '.join(missing)} line to write into")
    path.write_text("".join(lines), encoding="utf-8")
    return old


def _realign(old: str, new: str, rest: str) -> str:
    """``rest`` (spaces, then a comment) moved so that the comment keeps its column."""
    body = rest.lstrip(" ")
    if not body:
        return ""
    spaces = len(rest) - len(body) + len(old) - len(new)
    return " " * max(1, spaces) + body
