"""BENCHMARKS.md's whole-tick rows (``bench/run_all.py``'s ``step_rows``): the tick sending
on python-can's virtual bus, and, where ``bench/control_step.py`` measured it, the same tick sending
on the bench relay's socket, each judged against the same p99 target; results from before
the relay rows existed give none."""

from __future__ import annotations

import pytest

from .benchtools import tool

RELAY = "  same, {}, sending on the bench relay's socket (as caccd in cacc bench)"


def step_results(relay_p99: float | None) -> dict[str, float]:
    out = {"speedup_naive_over_precomputed": 2000.0, "precomputed_dot_us": 3.4}
    for key in ("tick_back_to_back", "tick_100hz"):
        out.update({f"{key}_p50_us": 100.0, f"{key}_p99_us": 150.0, f"{key}_max_us": 300.0})
    if relay_p99 is not None:
        for key in ("tick_relay_back_to_back", "tick_relay_100hz"):
            out.update({f"{key}_p50_us": 120.0, f"{key}_p99_us": relay_p99,
                        f"{key}_max_us": 400.0})
    return out


@pytest.mark.parametrize(("relay_p99", "expected"), [
    (None, []),
    (180.0, [(RELAY.format("100 Hz"), "120 / 180 / 400 us", "p99 < 200 us", "yes"),
             (RELAY.format("back to back"), "120 / 180 / 400 us", "p99 < 200 us", "yes")]),
    (250.0, [(RELAY.format("100 Hz"), "120 / 250 / 400 us", "p99 < 200 us", "**no**"),
             (RELAY.format("back to back"), "120 / 250 / 400 us", "p99 < 200 us",
              "**no**")]),
], ids=["before-the-relay-rows", "met", "missed"])
def test_the_relay_rows_follow_the_virtual_bus_rows_and_are_judged(relay_p99, expected):
    run_all = tool("run_all")
    rows = run_all.step_rows(step_results(relay_p99))
    assert [r[0] for r in rows[:4]] == [
        "Predictor step: naive eq. (8) / precomputed gains", "Gain dot products alone",
        "Whole tick, 100 Hz, p50 / p99 / max", "Whole tick, back to back"]
    assert [(*r, "yes" if run_all.JUDGED[r[0]] else "**no**") for r in rows[4:]] == expected
