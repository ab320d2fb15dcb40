"""The HIL's first slot goes out on the slot grid, at its own publication time, whatever
the phase of the moment the HIL started: off the grid, the first slot was the one already
due and went out up to a whole slot late (the first late slot of nearly every run)."""

from __future__ import annotations

import math
import uuid
from typing import Any

import can
import pytest

from cacc.scenario import load_scenario
from cacc_hil.hil import Hil
from cacc_hil.hil_timing import LATE
from cacc_hil.world.parts import FIRST_SLOTS


class StubTimer:
    """A timerfd that has always just expired once."""

    def __init__(self) -> None:
        self.armed: list[tuple[float, float]] = []

    def read(self) -> int:
        return 1

    def arm(self, at: float, period: float = 0.0) -> None:
        self.armed.append((at, period))


@pytest.fixture
def hil_at() -> Any:
    sc = load_scenario("paper-5")
    buses = [can.Bus(interface="virtual", channel=f"f-{uuid.uuid4().hex}")
             for _ in sc.followers]
    now = [0.0]
    h = Hil(sc, buses, clock=lambda: now[0])
    h.shell.timer = StubTimer()  # type: ignore[assignment]
    yield h, now
    for b in buses:
        b.shutdown()


@pytest.mark.parametrize("started", [100.0, 100.0037, 100.0079, 100.0099, 100.008, 7.25])
@pytest.mark.parametrize("late_by", [0.0, 0.0002, 0.0009])
def test_the_first_slot_is_published_on_the_grid_and_on_time(hil_at, started, late_by):
    h, now = hil_at
    wake = h.world.first_wake(started)
    slot, lead = h.world.grid.slot, h.world.lead
    n = (wake + lead) / slot
    assert n == pytest.approx(round(n), abs=1e-6)  # a slot's time less the lead
    assert started + FIRST_SLOTS * slot <= wake + 1e-9 < started + (FIRST_SLOTS + 1) * slot
    h.timing.timer_start = started
    now[0] = wake + late_by  # the timer fired, late_by after its time
    h.on_timer()
    assert h.world.next_slot is not None and h.world.next_slot - 1 == round(n)
    assert h.timing.stats.ticks == 1
    assert h.timing.late_slots == 0
    assert math.isclose(h.timing.stats.max_lateness, late_by, abs_tol=1e-6)
    assert late_by < LATE
