"""The watchdog ping keeps its period when the tick loop overruns: a wake-up that jumps past
the ping's tick still pings, so a loop that runs late is not taken for a hung one."""

from __future__ import annotations

import pytest

from .harness import Harness


class Notes:
    watchdog_interval = 1.0  # s: a ping every 0.5 s, 50 ticks at 100 Hz
    enabled = True

    def __init__(self) -> None:
        self.pings: list[int] = []
        self.k = lambda: -1

    def notify(self, *fields: str) -> None:
        if "WATCHDOG=1" in fields:
            self.pings.append(self.k())


@pytest.mark.parametrize("missed", [0, 1, 2, 6])
def test_pings_every_half_interval_even_when_every_wake_up_overruns(missed):
    h = Harness()
    notes = Notes()
    h.svc.sd = notes
    h.svc._watchdog_ticks = 50  # as the service derives it from WatchdogSec = 1 s
    notes.k = lambda: h.svc.k
    try:
        h.step(400 // (missed + 1), missed=missed)
    finally:
        h.close()
    gaps = [b - a for a, b in zip(notes.pings[:-1], notes.pings[1:], strict=True)]
    assert len(notes.pings) >= 7 and max(gaps) <= 50 + missed
