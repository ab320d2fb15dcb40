"""A python-can bus's file descriptor, where it has one whose readiness says whether a frame
waits (SocketCAN, the bench relay: no frames held in user space). The daemon selects on
them each tick."""

from __future__ import annotations

import can


def descriptor(bus: can.BusABC) -> int | None:
    """``bus.fileno()``, or None for a bus without a usable one (python-can's virtual
    bus raises, some interfaces answer -1)."""
    try:
        fd = bus.fileno()
    except (NotImplementedError, OSError, AttributeError):
        return None
    return fd if isinstance(fd, int) and fd >= 0 else None
