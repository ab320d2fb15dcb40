"""When each daemon engaged, on the scenario's tick grid, against the tick the simulation
expects, and whether the bench explains the difference.

The HIL publishes the engage frame (the DRIVER_HMI frame that shows the press) its lead
before the tick at which ``cacc.sim.driver_ticks`` engages every follower, and a daemon
engages at the first tick whose drain finds that frame. When the frame reached the bus less
than HOP before that tick (the HIL published the slot late), the daemon rightly engages a
tick later: a vehicle that starts too close then commands its jerk-limited brake 10 ms
later, which moves its acceleration by up to 0.15 m/s^2 in paper-5 (seen once in the VM
stage). The report's simulation engages each vehicle when its daemon did, so the agreement
checks the rest. Anything else is wrong and fails the run: no engagement, one before the
expected tick, or one later than the first tick after the frame reached the bus.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from cacc.modes import Code
from cacc_hil.report.setpoints import EARLY  # a stamp this much before a tick is that tick's
from cacc_hil.report.tables import DaemonMode, EngagementRow

HOP = 0.001  # s of scenario time from a frame's bus stamp until the daemon can read it: the
# relay forwards it after stamping (on kernel vcan the same softirq delivers it); half the
# HIL's lead, so a frame published on time must be read on time
BEFORE = 0.007  # s before the expected tick where the engage frame's stamp may lie: its lead
# (2 ms) and the clock map's error; the HMI frame before it came 20 ms earlier


@dataclass(frozen=True)
class Engagement:
    vehicle: int
    tick: int | None  # scenario tick of the daemon's first DRIVER_ENGAGE; None: none seen
    expected: int  # the tick the simulation engages it at from the script
    frame_t: float | None  # scenario s at which the engage frame reached the bus; None: unseen
    ts: float  # s, the tick

    @property
    def latest(self) -> int:
        """The latest tick the daemon may engage at: the first tick at or after HOP past
        the engage frame's stamp, the expected one if it came in time."""
        if self.frame_t is None:
            return self.expected
        return max(self.expected, math.ceil((self.frame_t + HOP) / self.ts - 1e-9))

    @property
    def ok(self) -> bool:
        return self.tick is not None and self.expected <= self.tick <= self.latest

    def model_tick(self) -> int:
        """The tick the report's simulation engages this vehicle at."""
        return self.expected if self.tick is None else self.tick

    def text(self) -> str:
        frame = ("its engage frame not found" if self.frame_t is None else
                 f"its engage frame reached the bus at t = {self.frame_t * 1000:+.1f} ms")
        if self.tick is None:
            return f"vehicle {self.vehicle}: never engaged ({frame})"
        lag = self.tick - self.expected
        if lag == 0:
            return f"vehicle {self.vehicle}: engaged at tick {self.tick}, as expected"
        when = f"{abs(lag)} tick{'s' if abs(lag) > 1 else ''} {'late' if lag > 0 else 'early'}"
        verdict = "the HIL published it late" if self.ok else "not explained by the bus"
        return (f"vehicle {self.vehicle}: engaged at tick {self.tick}, {when} ({frame}: "
                f"{verdict})")

    def row(self) -> EngagementRow:
        """As the report keeps it."""
        return EngagementRow(self.vehicle, self.tick, self.expected,
                             None if self.frame_t is None else round(self.frame_t, 5),
                             self.latest, self.ok, self.text())


def engage_tick(mode_changes: Sequence[DaemonMode], mono0: float | None,
                to_scenario: Callable[[float], float] | None, ts: float,
                time_scale: float) -> int | None:
    """The scenario tick of a daemon's first DRIVER_ENGAGE: exactly from the tick's deadline
    on CLOCK_MONOTONIC (``due_mono``) and the HIL's t = 0 on it, else from the wall stamp."""
    for m in mode_changes:
        if m.code != Code.DRIVER_ENGAGE.value:
            continue
        if m.due_mono is not None and mono0 is not None:
            return round((m.due_mono - mono0) / (ts * time_scale))
        if m.wall is not None and to_scenario is not None:
            return math.floor((to_scenario(m.wall) + EARLY) / ts)
        return None
    return None


def frame_time(hmi_t: np.ndarray, expected: int, ts: float) -> float | None:
    """The scenario time of the first HMI frame stamped from BEFORE ahead of the expected
    tick on (``hmi_t``: the channel's HMI frames, scenario seconds)."""
    later = hmi_t[hmi_t >= expected * ts - BEFORE]
    return float(later.min()) if later.size else None


def engagements(ticks: Sequence[int | None], frames: Sequence[float | None], expected: int,
                ts: float) -> list[Engagement]:
    """Per follower (vehicle 1 first), its engagement judged."""
    return [Engagement(v, k, expected, f, ts)
            for v, (k, f) in enumerate(zip(ticks, frames, strict=True), start=1)]
