"""The sedan profile's checksum: a byte sum over the frame ID, the length and the data.

The rule many car makers use on their powertrain frames (public DBC collections show it
for several): the two bytes of the 11-bit frame ID, the payload length and every payload
byte, summed modulo 256. cacc calls ``compute`` with the checksum's own bits zero, wherever
the DBC puts them, and writes or compares the result there. Nothing here imports cacc: a
car maker's checksum is a small package of its own.
"""

from __future__ import annotations


class AddressSum8:
    width = 8  # bits of the checksum signal this fills

    def compute(self, frame_id: int, data: bytes) -> int:
        return (sum(data) + (frame_id & 0xFF) + ((frame_id >> 8) & 0xFF) + len(data)) & 0xFF


ADDRESS_SUM8 = AddressSum8()
