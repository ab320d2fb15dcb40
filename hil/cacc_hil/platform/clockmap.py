"""Scenario time and wall time of one bench run, lined up through the whole run.

The HIL keeps scenario time on CLOCK_MONOTONIC. The recordings (the relay's stamps, or
candump's on kernel vcan), the daemons' log lines, the load monitor and the freeze probe
stamp with the wall clock. The HIL prints a wall reading for scenario t = 0 (``started``)
and for each scenario second (``progress``), each taken between two monotonic readings
(``hil_timing.wall_at``); a wall stamp maps to scenario time by interpolating between those pairs.

Through the start's pair alone, a wall clock that is slewed during the run would carry the
slew's whole drift into every later stamp: this machine's virtual clock, catching up after
its host paused it, was seen slewed by 0.5 % (ten times NTP's limit) for minutes and then
stepped by 5.8 s, so the end of a 30 s run would sit 150 ms off its ticks and a setpoint
that came on time would look late or early by as much. Through a pair every second, a
constant slew is followed exactly, and a step moves only the stamps of the second it fell in.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from cacc_hil.hil_records import Progress, Started, read_event


def started_mono(line: str) -> float | None:
    """CLOCK_MONOTONIC at scenario t = 0 from the HIL's ``started`` line; None for any
    other line."""
    ev = read_event(line)
    return ev.mono if isinstance(ev, Started) else None


def first_started_mono(hil_events: Sequence[str]) -> float | None:
    """``started_mono`` of the first ``started`` line among the HIL's events."""
    return next((m for m in map(started_mono, hil_events) if m is not None), None)


@dataclass(frozen=True)
class ClockMap:
    t: np.ndarray  # scenario seconds, increasing
    wall: np.ndarray  # the wall clock at those instants, non-decreasing
    time_scale: float  # wall seconds per scenario second

    @classmethod
    def of(cls, hil_events: Sequence[str], time_scale: float) -> ClockMap | None:
        """From the HIL's event lines; None before it started."""
        pairs: dict[float, float] = {}
        for line in hil_events:
            ev = read_event(line)
            if isinstance(ev, Started):
                pairs[0.0] = ev.wall
            elif isinstance(ev, Progress):
                pairs.setdefault(float(ev.t), ev.wall)
        if 0.0 not in pairs:
            return None
        t = np.array(sorted(pairs))
        # a step back of the wall clock has no inverse: hold the newest reading instead
        wall = np.maximum.accumulate(np.array([pairs[x] for x in t]))
        return cls(t, wall, time_scale)

    @property
    def t0(self) -> float:
        """The wall clock at scenario t = 0."""
        return float(self.wall[0])

    def to_wall(self, t: float) -> float:
        """The wall clock at scenario time ``t``."""
        return float(self._interp(np.asarray(t, dtype=float), self.t, self.wall,
                                  self.time_scale))

    def to_scenario(self, wall: float) -> float:
        """The scenario time at wall time ``wall``."""
        return float(self.scenario_of(np.asarray(wall, dtype=float)))

    def scenario_of(self, stamps: np.ndarray) -> np.ndarray:
        """Scenario times of wall ``stamps`` (an array)."""
        return self._interp(np.asarray(stamps, dtype=float), self.wall, self.t,
                            1.0 / self.time_scale)

    @staticmethod
    def _interp(x: np.ndarray, xp: np.ndarray, fp: np.ndarray, slope: float) -> np.ndarray:
        """Piecewise linear through the pairs; beyond them, the clock rate from the end."""
        y = np.interp(x, xp, fp)
        y = np.where(x < xp[0], fp[0] + (x - xp[0]) * slope, y)
        return np.where(x > xp[-1], fp[-1] + (x - xp[-1]) * slope, y)
