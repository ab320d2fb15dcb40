"""A message's signals packed and unpacked with integer shifts, compiled once from the DBC.

cantools encodes through three layers of dictionaries and bitstruct formats: about 5 us a
frame here, and a daemon and the HIL encode and decode some 30 frames every 10 ms. A
message whose signals are all little-endian (Intel) integers lies in its payload read as one
little-endian integer: signal ``s`` is bits ``start .. start + length - 1`` of it. This
module packs such a message with a shift and a mask per signal. The scaling is cantools'
own (each signal's ``conversion``), so a payload is bit for bit what cantools makes of the
same values; ``tests/test_bitpack.py`` holds the two equal over random values and payloads.

A message this cannot express (a big-endian, multiplexed or floating-point signal, a raw
range wider than its bits) gets no layout, and the codec keeps using cantools for it: a
vehicle's own DBC needs nothing but to load.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from cantools.database.can import Message, Signal
from cantools.database.conversion import IdentityConversion, LinearConversion

# how a signal scales: the two conversions cantools uses for nearly every signal are written
# out here with cantools' own arithmetic; any other is called as cantools' method
IDENTITY, LINEAR, CALL = 0, 1, 2


@dataclass(frozen=True, slots=True)
class _Bits:
    start: int
    mask: int  # (1 << length) - 1
    sign: int  # 1 << (length - 1) for a signed signal, 0 for an unsigned one
    kind: int  # IDENTITY, LINEAR or CALL
    scale: float
    offset: float
    to_raw: Callable[[float], int | float]  # cantools' scaling, physical -> raw
    to_scaled: Callable[[float, bool], Any]  # raw, decode_choices -> physical


@dataclass(frozen=True, slots=True)
class Layout:
    """The named signals of one message, in the order given to ``of``."""

    length: int  # bytes
    bits: tuple[_Bits, ...]

    @classmethod
    def of(cls, message: Message, names: Sequence[str]) -> Layout | None:
        """The layout of ``names`` in ``message``; None where only cantools can do it."""
        if message.is_multiplexed() or message.length > 8:
            return None
        by_name = {s.name: s for s in message.signals}
        bits = [_bits_of(by_name[n]) for n in names]
        if any(b is None for b in bits):
            return None
        return cls(message.length, tuple(b for b in bits if b is not None))

    def pack(self, values: Sequence[float]) -> bytearray:
        """The payload with each signal at its physical value (unused bits 0). Values must
        lie in the signal's DBC range, as cantools' strict mode requires: the codec clamps."""
        word = 0
        for b, value in zip(self.bits, values, strict=True):
            if b.kind == LINEAR:
                raw = round((value - b.offset) / b.scale)
            elif b.kind == IDENTITY:
                raw = round(value)
            else:
                raw = int(b.to_raw(value))
            word |= (raw & b.mask) << b.start
        return bytearray(word.to_bytes(self.length, "little"))

    def unpack(self, data: bytes | bytearray) -> list[Any]:
        """Each signal's physical value (int for an unscaled integer signal, as cantools)."""
        word = int.from_bytes(data, "little")
        out: list[Any] = []
        for b in self.bits:
            raw = (word >> b.start) & b.mask
            if raw & b.sign:
                raw -= b.mask + 1
            if b.kind == LINEAR:
                out.append(raw * b.scale + b.offset)
            elif b.kind == IDENTITY:
                out.append(raw)
            else:
                out.append(b.to_scaled(raw, False))
        return out


def _bits_of(sig: Signal) -> _Bits | None:
    if sig.byte_order != "little_endian" or sig.conversion.is_float or sig.is_multiplexer \
            or sig.multiplexer_ids:
        return None
    length = sig.length
    lo_raw, hi_raw = (-(1 << (length - 1)), (1 << (length - 1)) - 1) if sig.is_signed \
        else (0, (1 << length) - 1)
    conv = sig.conversion
    if sig.minimum is not None and sig.maximum is not None:
        ends = sorted((int(conv.numeric_scaled_to_raw(sig.minimum)),
                       int(conv.numeric_scaled_to_raw(sig.maximum))))
        if ends[0] < lo_raw or ends[1] > hi_raw:
            return None  # the DBC range does not fit the bits: cantools would refuse it
    else:
        return None  # no range to clamp to: a raw value could overflow its bits
    kind = {IdentityConversion: IDENTITY, LinearConversion: LINEAR}.get(type(conv), CALL)
    return _Bits(start=sig.start, mask=(1 << length) - 1,
                 sign=(1 << (length - 1)) if sig.is_signed else 0, kind=kind,
                 scale=float(conv.scale), offset=float(conv.offset),
                 to_raw=conv.numeric_scaled_to_raw, to_scaled=conv.raw_to_scaled)
