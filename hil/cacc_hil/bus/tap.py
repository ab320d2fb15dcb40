"""A read-only tap on one channel of the bench's relay, read in bulk.

    tap = Tap("@cacc-relay-4242-1/vcan1")
    frames = tap.frames()  # every frame since the last call: (channel, time, ID, payload)

The relay forwards a burst of frames to each reader as one ``send`` and keeps a bounded
queue per reader (``cacc_hil.bus.relay``): a tap that reads seldom only risks its own
frames, counted by the relay as dropped, and never delays another client. Where
``RelayBus`` reads one record per ``recv`` (so that a Notifier sees each frame), the tap
takes everything waiting in one ``recv`` and unpacks the records in one ``struct`` call:
``cacc monitor`` on the bench reads four vehicles' traffic this way, at a few microseconds
of CPU per thousand frames instead of a python-can Message each. It never sends.
"""

from __future__ import annotations

import can

from cacc.recording import Frame
from cacc_hil.bus import wire
from cacc_hil.bus.relaybus import open_client

READ_SIZE = 64 * 1024  # bytes per recv: a second of one vehicle's traffic
SKIPPED = wire.REMOTE | wire.ERROR  # not data: the monitor, like candump -L readers, skips


class Tap:
    def __init__(self, channel: str, label: str | None = None) -> None:
        """``label``: the channel's name in the frames it gives (default: the relay's)."""
        self._sock, self.channel, where = open_client(channel)
        self.label = label or self.channel
        self.channel_info = f"cacc-relay tap {self.channel} at {where}"
        self._partial = b""

    def frames(self) -> list[Frame]:
        """Every data frame waiting, in the relay's order. Raises CanOperationError once
        the relay has closed the connection."""
        chunks = [self._partial]
        while True:
            try:
                data = self._sock.recv(READ_SIZE)
            except (BlockingIOError, InterruptedError):
                break
            except OSError as err:
                raise can.CanOperationError(f"{self.channel_info}: {err}") from err
            if not data:
                raise can.CanOperationError(f"{self.channel_info}: the relay closed the "
                                            "connection")
            chunks.append(data)
        buf = b"".join(chunks)
        whole = len(buf) - len(buf) % wire.SIZE
        self._partial = buf[whole:]
        name = self.label
        return [(name, ts, can_id, data[:dlc])
                for ts, can_id, flags, dlc, data in wire.RECORD.iter_unpack(buf[:whole])
                if not flags & SKIPPED]

    def close(self) -> None:
        self._sock.close()
