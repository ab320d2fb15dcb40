"""Recordings read back for watching: candump -L files (the bench's, the logger unit's, a
vehicle's; ``.gz`` too), several merged into one stream by timestamp, and a replay clock that
hands the stream out at real speed or K times faster, paused and stepped."""

from __future__ import annotations

import gzip
import heapq
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from .errors import ConfigError

Frame = tuple[str, float, int, bytes]  # channel, timestamp, frame ID, payload


CAN_ERR_FLAG = 0x20000000  # linux/can.h: the ID of an error frame, as candump writes it
CAN_EFF_MASK = 0x1FFFFFFF  # linux/can.h: an extended frame's 29-bit ID


def _frames(path: Path) -> Iterator[Frame]:
    """Each data frame of a candump -L file, read as ``can.LogReader`` reads it (error and
    remote frames skipped) in a fifth of its time: a line split once, no Message built."""
    n = 0
    try:
        with _open(path) as lines:
            for n, line in enumerate(lines, 1):  # noqa: B007 (n names the line that failed)
                frame = _frame(line)
                if frame is not None:
                    yield frame
    except (ValueError, IndexError, UnicodeDecodeError, OSError, EOFError) as err:
        raise ConfigError(f"{path}: line {n or 1}: not a candump -L recording "
                          f"({type(err).__name__}: {err}); record with candump -L CHANNEL > "
                          "FILE") from None


def _open(path: Path) -> IO[str]:
    if path.suffix == ".gz":
        return gzip.open(path, "rt", encoding="ascii")
    return path.open(encoding="ascii")


def _frame(line: str) -> Frame | None:
    """``(1700000000.123456) vcan1 110#0011223344556677 [R|T]``; None for a blank line, an
    error frame, a remote frame. Raises ValueError or IndexError for any other line."""
    parts = line.split()
    if not parts:
        return None
    stamp, channel, body = parts[0], parts[1], parts[2]
    if stamp[0] != "(" or stamp[-1] != ")":
        raise ValueError(f"{stamp!r} is not a (timestamp)")
    ident, sep, payload = body.partition("#")
    if not sep or len(ident) not in (3, 8):
        raise ValueError(f"{body!r} is not ID#DATA")
    can_id = int(ident, 16)
    if len(ident) == 8:
        if can_id & CAN_ERR_FLAG:
            return None
        can_id &= CAN_EFF_MASK
    if payload[:1] == "R":
        return None
    if payload[:1] == "#":  # CAN FD: ID##<flags><data>
        payload = payload[2:]
    return channel, float(stamp[1:-1]), can_id, bytes.fromhex(payload)


def merged(paths: list[Path]) -> list[Frame]:
    """Every data frame of the recordings, merged by timestamp (each file in its order)."""
    for p in paths:
        if not p.is_file():
            raise ConfigError(f"{p}: no such recording")
        if p.suffix not in (".log", ".gz", ".txt"):
            raise ConfigError(f"{p}: not a candump -L recording (.log or .log.gz)")
    return list(heapq.merge(*(_frames(p) for p in paths), key=lambda f: f[1]))


@dataclass
class ReplayClock:
    """Where in a recording the replay is: ``advance(wall)`` gives the frames due by then,
    at ``speed`` times real time, none while paused; ``step`` gives the next ``dt`` of
    recording at once."""

    frames: list[Frame]
    speed: float = 1.0
    paused: bool = False
    position: int = 0
    t: float = field(init=False)  # the recording's time reached
    _wall: float | None = None  # wall time of the last advance

    def __post_init__(self) -> None:
        self.t = self.frames[0][1] if self.frames else 0.0

    @property
    def done(self) -> bool:
        return self.position >= len(self.frames)

    def advance(self, wall: float) -> list[Frame]:
        if self._wall is not None and not self.paused:
            self.t += (wall - self._wall) * self.speed
        self._wall = wall
        return self._up_to(self.t)

    def step(self, dt: float) -> list[Frame]:
        self.t += dt
        return self._up_to(self.t)

    def _up_to(self, t: float) -> list[Frame]:
        start = self.position
        while self.position < len(self.frames) and self.frames[self.position][1] <= t:
            self.position += 1
        if self.done:
            self.t = max(self.t, self.frames[-1][1] if self.frames else -math.inf)
        return self.frames[start:self.position]
