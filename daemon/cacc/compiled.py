"""Each message's decode and pack as one straight-line function, generated once from the DBC.

The codec's general path (``Codec.decode``/``_pack``) walks per-signal tables: the layout's
``_Bits`` objects, the range and type tables, ``zip`` and a list of arguments. Warm that is
a few microseconds a frame. But the daemon runs once every 10 ms, and between two ticks an
idle CPU loses what its caches held: run so, the same code costs several times as much
(``bench/control_step.py``'s paced rows), and a path costs by how much memory it touches more than
by how many operations it runs. A generated function touches one code object whose
constants are the message's shifts, masks, scalings and ranges, as ``dataclasses`` and
``namedtuple`` generate theirs.

The generated functions are a fast path only. They compute what the general path computes,
with the same expressions in the same order, so their results are bit for bit the same
(``tests/test_compiled_codec.py`` holds them equal over random payloads and values); where
anything is out of the ordinary (wrong length, invalid counter, CRC mismatch, a value out of
range or not finite) they return None, and the general path runs to raise its error.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

from e2e.p01 import e2e_p01_check

from .bitpack import CALL, IDENTITY, LINEAR, Layout

Decoding = Sequence[tuple[str, str, bool, bool, float, float]]  # field, signal, bool, int, lo, hi
Encoding = Sequence[tuple[str, str, float, float]]  # field, signal, lo, hi


def _build(name: str, lines: list[str], namespace: dict[str, Any]) -> Callable[..., Any]:
    source = "\n".join(lines) + "\n"
    exec(compile(source, f"<compiled {name}>", "exec"), namespace)
    fn: Callable[..., Any] = namespace[name]
    fn.__doc__ = source  # what it is, for a reader in a debugger
    return fn


def decoder(message: str, layout: Layout, decoding: Decoding, data_id: int | None,
            counter_modulo: int, kind: type, received: type
            ) -> Callable[[bytes | bytearray], Any]:
    """``f(data)``: ``received(message, kind(*fields), counter)`` of a good payload, None
    of any payload the general path would refuse."""
    ns: dict[str, Any] = {"_kind": kind, "_received": received, "_check": e2e_p01_check}
    lines, args = _checked_fields("decode", layout, decoding, data_id, counter_modulo, ns)
    lines.append(f"    return _received({message!r}, _kind({', '.join(args)}), counter)")
    return _build("decode", lines, ns)


def checker(layout: Layout, decoding: Decoding, data_id: int | None, counter_modulo: int
            ) -> Callable[[bytes | bytearray], int | None]:
    """``f(data)``: every check of ``decoder`` and no value built: the alive counter of a
    good payload (NO_COUNTER without E2E), None of any payload the general path would
    refuse. For a reader that counts every frame but uses few of their values."""
    ns: dict[str, Any] = {"_check": e2e_p01_check}
    lines, _args = _checked_fields("check", layout, decoding, data_id, counter_modulo, ns)
    lines.append("    return counter")
    return _build("check", lines, ns)


NO_COUNTER = -1  # checker's answer for a good payload of a message without E2E


def _checked_fields(name: str, layout: Layout, decoding: Decoding, data_id: int | None,
                    counter_modulo: int, ns: dict[str, Any]) -> tuple[list[str], list[str]]:
    """The lines that check a payload and compute each field (``v0``, ``v1``, ...), and the
    fields' expressions as the value's constructor takes them."""
    lines = [f"def {name}(data):", f"    if len(data) != {layout.length}:", "        return None"]
    if data_id is None:
        lines.append(f"    counter = {'None' if name == 'decode' else NO_COUNTER}")
    else:
        lines += ["    counter = data[1] & 15", f"    if counter >= {counter_modulo}:",
                  "        return None", f"    if not _check(bytearray(data), {data_id}):",
                  "        return None"]
    lines.append("    w = int.from_bytes(data, 'little')")
    args = []
    for i, (b, (_f, _sig, is_bool, is_int, lo, hi)) in enumerate(
            zip(layout.bits, decoding, strict=True)):
        lines.append(f"    v{i} = (w >> {b.start}) & {b.mask}")
        if b.sign:
            lines += [f"    if v{i} & {b.sign}:", f"        v{i} -= {b.mask + 1}"]
        if b.kind == LINEAR:
            lines.append(f"    v{i} = v{i} * {b.scale!r} + {b.offset!r}")
        elif b.kind == CALL:
            ns[f"_scaled{i}"] = b.to_scaled
            lines.append(f"    v{i} = _scaled{i}(v{i}, False)")
        low, high = _literal(lo, f"_lo{i}", ns), _literal(hi, f"_hi{i}", ns)
        lines += [f"    if v{i} < {low} or v{i} > {high}:", "        return None"]
        args.append(f"bool(v{i})" if is_bool else f"int(v{i})" if is_int else f"float(v{i})")
    return lines, args


def packer(layout: Layout, encoding: Encoding,
           values_of: Callable[[Any], tuple[Any, ...]]) -> Callable[[Any], bytearray | None]:
    """``f(value)``: the payload of ``value`` with every field clamped to its DBC range and
    the layout's signals after the fields (the E2E CRC and counter) written as 0; None if a
    field is not finite."""
    ns: dict[str, Any] = {"_values_of": values_of, "_finite": math.isfinite}
    n = len(encoding)
    lines = ["def pack(value):", f"    ({''.join(f'v{i}, ' for i in range(n))}) = "
             "_values_of(value)"]
    words = []
    for i, (b, (_f, _sig, lo, hi)) in enumerate(zip(layout.bits, encoding, strict=False)):
        # float(v) and the clamp as _pack, then the raw value as Layout.pack
        low, high = _literal(lo, f"_lo{i}", ns), _literal(hi, f"_hi{i}", ns)
        lines += [f"    v{i} = float(v{i})", f"    if not _finite(v{i}):", "        return None",
                  f"    v{i} = {low} if v{i} < {low} else {high} if v{i} > {high} else v{i}"]
        lines.append(f"    r{i} = " + _raw(b, i, ns))
        words.append(f"((r{i} & {b.mask}) << {b.start})")
    for j, b in enumerate(layout.bits[n:], start=n):  # header signals: raw value of 0
        lines.append(f"    r{j} = " + _raw(b, j, ns, value="0"))
        words.append(f"((r{j} & {b.mask}) << {b.start})")
    lines.append(f"    return bytearray(({' | '.join(words) or '0'}).to_bytes({layout.length}, "
                 "'little'))")
    return _build("pack", lines, ns)


def _literal(x: float, name: str, ns: dict[str, Any]) -> str:
    """``x`` as source: its repr (which reads back as the same float) when finite, else a
    name bound to it in ``ns``."""
    if math.isfinite(x):
        return repr(float(x))
    ns[name] = x
    return name


def _raw(b: Any, i: int, ns: dict[str, Any], value: str | None = None) -> str:
    """The expression of signal ``i``'s raw value, as ``Layout.pack`` computes it."""
    v = value if value is not None else f"v{i}"
    if b.kind == LINEAR:
        return f"round(({v} - {b.offset!r}) / {b.scale!r})"
    if b.kind == IDENTITY:
        return f"round({v})"
    ns[f"_raw{i}"] = b.to_raw
    return f"int(_raw{i}({v}))"
