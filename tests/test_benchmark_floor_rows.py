"""BENCHMARKS.md's floors under the HIL's lateness (``bench/run_all.py``'s
``wake_floor_row``): one row per floor that ``bench/headroom.py`` measured, idle without
and with the cpu_dma_latency hold and beside the busy process, each saying which it is.
Beside the busy runs' late slots, what the host stole of the CPUs in those runs
(``stolen``)."""

from __future__ import annotations

import pytest

from .benchtools import floor, headroom, tool

FLOOR = "  floor: a lone SCHED_FIFO timerfd loop at 100 Hz, no work, wakes > 1 ms late"


def test_one_row_per_floor_measured_saying_which():
    head = headroom([], wake_floor=floor(6, None), wake_floor_held=floor(7, 0),
                    wake_floor_busy=floor(60, 0))
    assert tool("run_all").wake_floor_row(head) == [
        (FLOOR + how, value, "baseline") for how, value in [
            (" (no cpu_dma_latency hold)", "6 of 3000 (0.20 %)"),
            (" (cpu_dma_latency 0 us held)", "7 of 3000 (0.23 %)"),
            (", beside the busy process (cpu_dma_latency 0 us held)", "60 of 3000 (2.00 %)")]]


@pytest.mark.parametrize(("steal", "idle", "expected"), [
    ([], None, ""),  # no run measured the host's steal
    ([0.02, 0.12, 0.04], 0.004,
     "; the host stole 2-12 % of the CPUs in those runs (mean 6.0 %, the idle run 0.4 %)"),
    ([0.05], None, "; the host stole 5 % of the CPUs in each of those runs (mean 5.0 %)"),
    ([0.0002, 0.0007, 0.0], 0.0,
     "; the host stole 0.0-0.1 % of the CPUs in those runs (mean 0.0 %, the idle run 0.0 %)"),
    ([0.0002, 0.0002], None,
     "; the host stole 0.0 % of the CPUs in each of those runs (mean 0.0 %)"),
], ids=["none", "busy-and-idle", "no-idle-steal", "all-under-1-percent", "alike"])
def test_the_busy_rows_say_what_the_host_stole_beside_the_late_slots(steal, idle, expected):
    assert tool("run_all").stolen(steal, idle) == expected
