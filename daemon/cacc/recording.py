"""Recordings read back for watching: candump -L files (the bench's, the logger unit's, a
vehicle's; ``.gz`` too), several merged into one stream by timestamp, and a replay clock that
hands the stream out at real speed or K times faster, paused and stepped."""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import can

from .errors import ConfigError

Frame = tuple[str, float, int, bytes]  # channel, timestamp, frame ID, payload


def _frames(path: Path) -> Iterator[Frame]:
    n = 0  # messages read: the one that failed is on line n + 1
    try:
        with can.LogReader(str(path)) as reader:
            for m in reader:
                n += 1
                if m.is_error_frame or m.is_remote_frame:
                    continue
                yield str(m.channel), float(m.timestamp), m.arbitration_id, bytes(m.data)
    except (ValueError, IndexError, UnicodeDecodeError, OSError, EOFError) as err:
        raise ConfigError(f"{path}: line {n + 1}: not a candump -L recording "
                          f"({type(err).__name__}: {err}); record with candump -L CHANNEL > "
                          "FILE") from None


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
