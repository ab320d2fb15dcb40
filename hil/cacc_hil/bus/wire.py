"""The relay's wire format: one fixed-size record per classic CAN frame, both directions.

A record is 24 bytes, little-endian: timestamp (float64, wall-clock seconds, stamped by the
relay when it received the frame), arbitration ID (uint32), flags (uint8), DLC (uint8), two
pad bytes and eight data bytes. A client opens with one line, ``HELLO + channel + "\\n"``,
and the relay answers ``OK\\n`` or ``ERR <why>\\n``. Fixed records keep both sides to one
``struct`` call per frame and let the relay forward a burst of frames as one ``send``.
"""

from __future__ import annotations

import struct

RECORD = struct.Struct("<dIBB2x8s")
SIZE = RECORD.size  # 24 bytes
STAMP = struct.Struct("<d")  # the timestamp at offset 0, rewritten by the relay
HELLO = b"CACC-RELAY/1 "
OK = b"OK\n"

EXTENDED = 0x01
REMOTE = 0x02
ERROR = 0x04

CAN_ERR_FLAG = 0x20000000  # linux/can.h, as candump writes an error frame

# Where the relay listens. By default an abstract Unix socket (Linux's abstract namespace: no
# file, gone with the relay), named cacc-relay-PID-N, which is written "@NAME" wherever an
# address is printed or given and bound as "\0NAME"; with --tcp, loopback only.
HOST = "127.0.0.1"
ABSTRACT = "@"
NAME_PREFIX = "cacc-relay-"


def bound(written: str) -> str:
    """The abstract socket's address as the kernel takes it: ``@NAME`` -> ``\0NAME``."""
    return "\0" + written.removeprefix(ABSTRACT)


def written(address: str) -> str:
    """The abstract socket's address as it is printed and given: ``\0NAME`` -> ``@NAME``."""
    return ABSTRACT + address.removeprefix("\0")


def is_relay_address(address: str, tcp: bool) -> bool:
    """What a relay prints when it has started: ``HOST:PORT`` with ``tcp``, else ``@NAME``."""
    return address.startswith(f"{HOST}:" if tcp else ABSTRACT + NAME_PREFIX)
CAN_ERR_BUSERROR = 0x00000080


def candump_lines(chunk: bytes | bytearray, channel: str) -> str:
    """``candump -L`` lines for the records in ``chunk``, as python-can's CanutilsLogWriter
    writes them (so ``can.LogReader`` and ``cantools decode`` read the file)."""
    out = []
    for ts, can_id, flags, dlc, data in RECORD.iter_unpack(chunk):
        if flags & ERROR:
            out.append(f"({ts:f}) {channel} {CAN_ERR_FLAG | CAN_ERR_BUSERROR:08X}#\n")
            continue
        ident = f"{can_id:08X}" if flags & EXTENDED else f"{can_id:03X}"
        body = "R" if flags & REMOTE else data[:dlc].hex().upper()
        out.append(f"({ts:f}) {channel} {ident}#{body} R\n")
    return "".join(out)
