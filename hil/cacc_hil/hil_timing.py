"""How the HIL's shell keeps its publication slots: what counts as late, the slots'
lateness and compute (``SlotTiming``), and the wall-clock stamp of a clock instant
(``wall_at``), with which the report maps the daemons' wall stamps to scenario time."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from caccd.stats import DeadlineStats

LATE = 0.001  # s: a slot published later than this counts as late
LATE_KEPT = 1000  # late slots whose times the summary keeps
WALL_READINGS = 3  # wall readings, each between two monotonic ones, for the start's stamp


def wall_at(t: float, clock: Callable[[], float], time_scale: float,
            readings: int = WALL_READINGS) -> float:
    """The wall-clock time at ``clock`` time ``t``: of ``readings`` wall readings each taken
    between two of ``clock``, the one in the tightest pair (a preemption between two
    readings widens their pair, which is then passed over)."""
    best = (math.inf, 0.0)
    for _ in range(readings):
        before = clock()
        wall = time.time()
        after = clock()
        if after - before < best[0]:
            best = (after - before, wall + (t - (before + after) / 2) * time_scale)
    return best[1]


@dataclass
class SlotTiming:
    """How the HIL kept its slots: lateness and compute per published slot, the late ones,
    wake-ups, the armed wake-up, the CPU it spent on the scenario, collector pauses."""

    stats: DeadlineStats = field(default_factory=lambda: DeadlineStats(window=100_000))
    late_slots: int = 0  # published more than LATE after their time
    # the late ones' (wall time of the wake-up, lateness in ms), the first LATE_KEPT: the
    # report lines them up with the freeze probe's stops, which are in wall time
    late: list[tuple[float, float]] = field(default_factory=list)
    wakes: int = 0
    armed: float = math.inf  # clock time the timer is set for
    timer_start: float = 0.0  # clock time the timer started
    cpu_at_start: float = 0.0  # process CPU s when the scenario started
    cpu_scenario: float = 0.0  # process CPU s the scenario took
    gc_ms: float = 0.0  # collector pauses since the last slot
    gc_t0: float = 0.0
