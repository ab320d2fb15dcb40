"""BENCHMARKS.md's floors under the HIL's lateness (``bench/run_all.py``'s
``wake_floor_row``): one row per floor that ``bench/headroom.py`` measured, idle without
and with the cpu_dma_latency hold and beside the busy process, each saying which it is;
results from before a floor existed give no row for it. Beside the busy runs' late slots,
what the host stole of the CPUs in those runs (``stolen``)."""

from __future__ import annotations

import pytest

from .benchtools import tool


def floor(late: int, us: int | None) -> dict[str, object]:
    return {"wakes": 3000, "late": late, "sched_fifo": True, "cpu_dma_latency": us,
            "late_percent": 100.0 * late / 3000}


FLOOR = "  floor: a lone SCHED_FIFO timerfd loop at 100 Hz, no work, wakes > 1 ms late"


@pytest.mark.parametrize(("keys", "expected"), [
    ((), []),
    (("wake_floor",), [(" (no cpu_dma_latency hold)", "6 of 3000 (0.20 %)")]),
    (("wake_floor", "wake_floor_held"),
     [(" (no cpu_dma_latency hold)", "6 of 3000 (0.20 %)"),
      (" (cpu_dma_latency 0 us held)", "7 of 3000 (0.23 %)")]),
    (("wake_floor", "wake_floor_held", "wake_floor_busy"),
     [(" (no cpu_dma_latency hold)", "6 of 3000 (0.20 %)"),
      (" (cpu_dma_latency 0 us held)", "7 of 3000 (0.23 %)"),
      (", beside the busy process (cpu_dma_latency 0 us held)", "60 of 3000 (2.00 %)")]),
], ids=["none", "idle", "idle-and-held", "and-busy"])
def test_one_row_per_floor_measured_saying_which(keys, expected):
    run_all = tool("run_all")
    measured = {"wake_floor": floor(6, None), "wake_floor_held": floor(7, 0),
                "wake_floor_busy": floor(60, 0)}
    rows = run_all.wake_floor_row({k: measured[k] for k in keys})
    assert rows == [(FLOOR + how, value, "baseline") for how, value in expected]


@pytest.mark.parametrize(("steal", "idle", "expected"), [
    (None, None, ""),  # results from before steal was recorded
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
