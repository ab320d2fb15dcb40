"""One vehicle message through its DBC: payload <-> the physical values of the signals a
profile maps, each by its own shift and mask, with the message's integrity (counter,
checksum) checked and written. ``cacc.vehicle_codec`` builds the inputs on it, and
``cacc.radar_list`` an object radar's frames. Pure: no I/O, no clock.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from cantools.database.can import Message, Signal

from .bitfield import BitField
from .errors import FrameError
from .integrity import Integrity
from .profile import Used
from .vehicle_compiled import Pack, packer


@dataclass(frozen=True, slots=True)
class _Bits:
    """One signal's place in the payload and its scaling (cantools' own conversion)."""

    field: BitField
    sign: int  # 1 << (width - 1) for a signed signal, 0 for an unsigned one
    lo: float  # the DBC's range, physical
    hi: float
    to_raw: Callable[[float], int | float]
    to_scaled: Callable[[int], Any]

    @classmethod
    def of(cls, sig: Signal, length: int) -> _Bits:
        conv = sig.conversion
        return cls(BitField.of(sig, length), 1 << (sig.length - 1) if sig.is_signed else 0,
                   float(sig.minimum) if sig.minimum is not None else -math.inf,
                   float(sig.maximum) if sig.maximum is not None else math.inf,
                   conv.numeric_scaled_to_raw,
                   lambda raw: conv.raw_to_scaled(raw, decode_choices=False))

    def get(self, data: bytes | bytearray) -> float:
        raw = self.field.get(data)
        if self.sign and raw & self.sign:
            raw -= self.sign << 1
        return float(self.to_scaled(raw))

    def put(self, data: bytearray, value: float) -> None:
        raw = round(self.to_raw(value))
        self.field.put(data, raw & self.field.mask)


class MessageCodec:
    """One mapped vehicle message: payload <-> the physical values (DBC units) of the signals
    the profile uses, each by its own shift and mask, Intel or Motorola. Signals it does not
    use are sent as zero bits and never read, so a DBC whose unused signals overlap (loaded
    non-strictly) costs nothing."""

    def __init__(self, used: Used) -> None:
        self.used = used
        self.message: Message = used.message
        self.name = used.message.name
        self.frame_id = used.message.frame_id
        self.length = used.message.length
        self.integrity: Integrity = used.integrity
        self.bits = {s.name: _Bits.of(s, self.length) for s in self.message.signals
                     if not s.is_float}

    def decode(self, data: bytes | bytearray, names: tuple[str, ...]) -> tuple[list[float],
                                                                              int | None]:
        """The physical values of signals ``names`` and the counter; FrameError when the frame
        must not be used."""
        if len(data) != self.length:
            raise FrameError(f"{self.name}: {len(data)} bytes, its DBC says {self.length}",
                             "length")
        why, counter = self.integrity.check(data, self.frame_id)
        if why is not None:
            text = "invalid counter" if why == "counter" else "checksum mismatch"
            raise FrameError(f"{self.name}: {text}", why)
        out = []
        for name in names:
            b = self.bits[name]
            v = b.get(data)
            if v < b.lo - 1e-9 * max(1.0, abs(b.lo)) or v > b.hi + 1e-9 * max(1.0, abs(b.hi)):
                raise FrameError(f"{self.name}.{name}: {v} outside the DBC range", "range")
            out.append(v)
        return out, counter

    def packer(self, names: tuple[str, ...]) -> Pack:
        """The generated pack of signals ``names``, in that order (``cacc.vehicle_compiled``)."""
        by_name = {s.name: s for s in self.message.signals}
        return packer(self.length, [by_name[n] for n in names])

    def encode(self, values: Mapping[str, float], counter: int) -> bytes:
        """The payload carrying ``values`` (clamped to their ranges), counter and checksum
        written by the message's integrity scheme."""
        data = bytearray(self.length)
        for name, v in values.items():
            if not math.isfinite(v):
                raise FrameError(f"{self.name}.{name}: value {v} is not finite", "nonfinite")
            b = self.bits[name]
            b.put(data, b.lo if v < b.lo else b.hi if v > b.hi else v)
        self.integrity.protect(data, counter, self.frame_id)
        return bytes(data)
