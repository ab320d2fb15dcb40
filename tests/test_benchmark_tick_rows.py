"""BENCHMARKS.md's whole-tick rows (``bench/run_all.py``'s ``step_rows``): the tick sending
on python-can's virtual bus, and, where ``bench/control_step.py`` measured it, the same tick sending
on the bench relay's socket, each judged against the same p99 target."""

from __future__ import annotations

import pytest

from .benchtools import tool

RELAY = "  same, {}, sending on the bench relay's socket (as caccd in cacc bench)"


def step_results(relay_p99: float):
    from result_records import Spread, StepResult

    ticks = {k: Spread(100.0, 150.0, 300.0) for k in ("back_to_back", "100hz")}
    ticks |= {k: Spread(120.0, relay_p99, 400.0)
              for k in ("relay_back_to_back", "relay_100hz")}
    return StepResult("test", 7000.0, 3.4, 20.0, 2000.0, ticks)


@pytest.mark.parametrize(("relay_p99", "expected"), [
    (180.0, [(RELAY.format("100 Hz"), "120 / 180 / 400 us", "p99 < 200 us", "yes"),
             (RELAY.format("back to back"), "120 / 180 / 400 us", "p99 < 200 us", "yes")]),
    (250.0, [(RELAY.format("100 Hz"), "120 / 250 / 400 us", "p99 < 200 us", "**no**"),
             (RELAY.format("back to back"), "120 / 250 / 400 us", "p99 < 200 us",
              "**no**")]),
], ids=["met", "missed"])
def test_the_relay_rows_follow_the_virtual_bus_rows_and_are_judged(relay_p99, expected):
    run_all = tool("run_all")
    rows = run_all.step_rows(step_results(relay_p99))
    assert [r[0] for r in rows[:4]] == [
        "Predictor step: naive eq. (8) / precomputed gains", "Gain dot products alone",
        "Whole tick, 100 Hz, p50 / p99 / max", "Whole tick, back to back"]
    assert [(*r, "yes" if run_all.JUDGED[r[0]] else "**no**") for r in rows[4:]] == expected
