"""A vehicle message's decode and pack as one straight-line function, generated once.

The same idea as ``cacc.compiled`` for our contract's frames, for the car's own: the
general path (``MessageCodec.decode`` and ``Field.to_si``) walks per-signal objects and
builds a dict a frame; the generated function reads the payload as one integer per byte
order, and each mapped signal with its shift, mask, sign, scaling, range and SI factor as
constants. It computes what the general path computes, with the same expressions in the
same order, so the values are bit for bit the same (``tests/test_vehicle_compiled.py``).
Where anything is out of the ordinary (wrong length, an invalid counter, a checksum
mismatch, a value out of range) it returns None and the general path runs to raise the
error with its reason.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

from cantools.database.can import Signal
from cantools.database.conversion import IdentityConversion, LinearConversion

from .bitfield import BitField
from .compiled import _build, _literal
from .integrity import Integrity

Decode = Callable[[bytes | bytearray], "tuple[int | None, tuple[float, ...]] | None"]
Pack = Callable[..., "bytearray | None"]


def _word(order: str) -> str:
    return "wl" if order == "little" else "wb"


def _scaled(sig: Signal, raw: str, i: int, ns: dict[str, Any]) -> str:
    """The physical value of raw ``raw``, as cantools' conversion computes it."""
    conv = sig.conversion
    if isinstance(conv, LinearConversion):
        return f"{raw} * {float(conv.scale)!r} + {float(conv.offset)!r}"
    if isinstance(conv, IdentityConversion):
        return raw
    ns[f"_conv{i}"] = conv.raw_to_scaled
    return f"_conv{i}({raw}, False)"


def decoder(name: str, length: int, integrity: Integrity, frame_id: int,
            fields: Sequence[tuple[Signal, str, Any]]) -> Decode:
    """``f(data)``: (counter, SI values of ``fields``) of a good payload, None of any the
    general path refuses. ``fields``: (signal, "level" or "flag", the SI factor or the
    flag's (equals, above, value while on))."""
    ns: dict[str, Any] = {"_verify": integrity.verify}
    orders = {BitField.of(sig, length).order for sig, _k, _x in fields}
    if integrity.counter is not None:
        orders.add(integrity.counter.order)
    lines = ["def decode(data):", f"    if len(data) != {length}:", "        return None"]
    lines += [f"    {_word(o)} = int.from_bytes(data, {o!r})" for o in sorted(orders)]
    c = integrity.counter
    if c is None:
        lines.append("    counter = None")
    else:
        lines += [f"    counter = ({_word(c.order)} >> {c.shift}) & {c.mask}",
                  f"    if counter >= {integrity.modulo}:", "        return None"]
    if integrity.verify is not None:
        lines += [f"    if not _verify(bytes(data), {frame_id}):", "        return None"]
    out = []
    for i, (sig, kind, how) in enumerate(fields):
        b = BitField.of(sig, length)
        lines.append(f"    r{i} = ({_word(b.order)} >> {b.shift}) & {b.mask}")
        if sig.is_signed:
            sign = 1 << (sig.length - 1)
            lines += [f"    if r{i} & {sign}:", f"        r{i} -= {sign << 1}"]
        lines.append(f"    v{i} = {_scaled(sig, f'r{i}', i, ns)}")
        lo = float(sig.minimum) if sig.minimum is not None else -math.inf
        hi = float(sig.maximum) if sig.maximum is not None else math.inf
        low = _literal(lo - 1e-9 * max(1.0, abs(lo)), f"_lo{i}", ns)
        high = _literal(hi + 1e-9 * max(1.0, abs(hi)), f"_hi{i}", ns)
        lines += [f"    if v{i} < {low} or v{i} > {high}:", "        return None"]
        if kind == "level":
            out.append(f"float(v{i}) * {float(how)!r}")
        else:
            equals, above, on = how
            if equals is not None:
                ns[f"_eq{i}"] = equals
                out.append(f"({float(on)!r} if r{i} in _eq{i} else 0.0)")
            elif above is not None:
                out.append(f"({float(on)!r} if v{i} > {float(above)!r} else 0.0)")
            else:
                out.append(f"({float(on)!r} if v{i} != 0 else 0.0)")
    lines.append(f"    return counter, ({''.join(v + ', ' for v in out)})")
    return _build("decode", lines, ns)


def packer(length: int, signals: Sequence[Signal]) -> Pack:
    """``f(*values)``: the payload with ``signals`` at ``values`` (physical, clamped to
    their ranges) and every other bit 0; None if a value is not finite."""
    ns: dict[str, Any] = {"_finite": math.isfinite}
    args = ", ".join(f"v{i}" for i in range(len(signals)))
    lines = [f"def pack({args}):"]
    words: dict[str, list[str]] = {"little": [], "big": []}
    for i, sig in enumerate(signals):
        b = BitField.of(sig, length)
        lo = float(sig.minimum) if sig.minimum is not None else -math.inf
        hi = float(sig.maximum) if sig.maximum is not None else math.inf
        low, high = _literal(lo, f"_lo{i}", ns), _literal(hi, f"_hi{i}", ns)
        lines += [f"    if not _finite(v{i}):", "        return None",
                  f"    v{i} = {low} if v{i} < {low} else {high} if v{i} > {high} else v{i}"]
        ns[f"_raw{i}"] = sig.conversion.numeric_scaled_to_raw
        lines.append(f"    r{i} = round(_raw{i}(v{i}))")
        words[b.order].append(f"((r{i} & {b.mask}) << {b.shift})")
    little = " | ".join(words["little"]) or "0"
    big = " | ".join(words["big"]) or "0"
    lines += [f"    wl = {little}", f"    wb = {big}",
              f"    return bytearray((wl | int.from_bytes(wb.to_bytes({length}, 'big'), "
              f"'little')).to_bytes({length}, 'little'))"]
    return _build("pack", lines, ns)
