"""One unsigned field of a CAN payload, read and written in place, in either byte order.

A message's counter and checksum are written after its other signals and read before them;
they sit anywhere a car maker put them, Intel (little-endian) or Motorola (big-endian). This
is the DBC's own bit numbering (cantools': ``start`` is the least significant bit of an
Intel signal, the most significant of a Motorola one), checked against cantools in
``tests/test_bitfield.py``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

from cantools.database.can import Signal


@dataclass(frozen=True, slots=True)
class BitField:
    length: int  # payload bytes
    shift: int  # of the field in the payload read as one integer in ``order``
    mask: int  # (1 << width) - 1
    order: Literal["little", "big"]  # Intel or Motorola

    @classmethod
    def of(cls, signal: Signal, length: int) -> BitField:
        width = signal.length
        if signal.byte_order == "little_endian":
            return cls(length, signal.start, (1 << width) - 1, "little")
        # Motorola: start is the MSB, numbered bit 7..0 within byte 0, 15..8 within byte 1...
        msb = (signal.start // 8) * 8 + (7 - signal.start % 8)  # from the payload's first bit
        return cls(length, length * 8 - msb - width, (1 << width) - 1, "big")

    @property
    def width(self) -> int:
        return self.mask.bit_length()

    @property
    def byte(self) -> int | None:
        """The payload byte this field is, when it is one whole byte (a checksum often is):
        then it is read and written as that byte."""
        if self.mask != 0xFF or self.shift % 8:
            return None
        k = self.shift // 8
        return k if self.order == "little" else self.length - 1 - k

    def get(self, data: bytes | bytearray) -> int:
        return (int.from_bytes(data[:self.length], self.order) >> self.shift) & self.mask

    def put(self, data: bytearray, value: int) -> None:
        whole = int.from_bytes(data[:self.length], self.order)
        whole = (whole & ~(self.mask << self.shift)) | ((value & self.mask) << self.shift)
        data[:self.length] = whole.to_bytes(self.length, self.order)

    def cleared(self, data: bytes | bytearray) -> bytes:
        """``data`` with this field's bits zero: what a checksum is computed over."""
        out = bytearray(data)
        self.put(out, 0)
        return bytes(out)


def byte_wise(field: BitField) -> tuple[Callable[[bytes | bytearray], int],
                                        Callable[[bytearray, int], None],
                                        Callable[[bytes | bytearray], bytes]]:
    """``field``'s get, put and cleared, by byte index where it is one whole byte (the
    same results, a fifth of the time), else its own."""
    k = field.byte
    if k is None:
        return field.get, field.put, field.cleared

    def get(data: bytes | bytearray) -> int:
        return data[k]

    def put(data: bytearray, value: int) -> None:
        data[k] = value & 0xFF

    def cleared(data: bytes | bytearray) -> bytes:
        out = bytearray(data)
        out[k] = 0
        return bytes(out)

    return get, put, cleared
