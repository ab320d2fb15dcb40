"""BENCHMARKS.md's baseline under the busy runs' late HIL slots (``bench/run_all.py``'s
``calm_busy_row``): the same count over only the runs the host stole less than 1 % of the
CPUs' time from, saying how many runs those were; the judged row still counts every run,
and runs without a steal figure give no row."""

from __future__ import annotations

import dataclasses

import pytest
from result_records import FootprintResult, ScaleResult

from .benchtools import headroom, headroom_run, tool

ROW = "  same, only the busy runs the host stole < 1 % of the CPUs from"


def run(steal: float | None, late: int, slots: int = 3000):
    return headroom_run(steal=steal, hil_late_slots=late, hil_slots=slots)


@pytest.mark.parametrize(("busy", "discarded", "expected"), [
    ([], [], None),
    ([run(None, 5)], [], None),
    ([run(0.09, 150), run(0.005, 1), run(0.0, 0)], [], "1 of 6000 (0.02 %) in 2 of 3 runs"),
    ([run(0.05, 80), run(0.02, 14)], [], "none of the 2 runs"),
    # a run made again after a platform stall counts too, as in the judged row
    ([run(0.0, 0)], [run(0.002, 3)], "3 of 6000 (0.05 %) in 2 of 2 runs"),
    # exactly the bound is not calm
    ([run(0.01, 9), run(0.0, 0)], [], "0 of 3000 (0.00 %) in 1 of 2 runs"),
], ids=["no-runs", "no-steal-figures", "some-calm", "none-calm", "discarded-too", "bound"])
def test_the_calm_runs_are_counted_apart(busy, discarded, expected):
    rows = tool("run_all").calm_busy_row(headroom(busy, discarded))
    assert rows == ([] if expected is None else [(ROW, expected, "baseline")])


def test_the_judged_row_still_counts_every_run():
    run_all = tool("run_all")
    busy = [run(0.09, 150), run(0.0, 0)]
    fields = {f.name: 1.0 for f in dataclasses.fields(FootprintResult)} | {
        "machine": "test", "bus": "relay", "overruns": 0, "mode": "CACC",
        "mode_codes": ["INPUTS_VALID", "DRIVER_ENGAGE"], "cpu_dma_latency": None,
        "cpu_share_percent": 7.0}
    f = FootprintResult(**fields)
    scale = ScaleResult("test", 15.0, [])
    rows = run_all.headroom_rows(headroom(busy), f, f, scale, [], f, f)
    name, value, _target = next(r for r in rows if r[0].startswith("  same, beside a busy"))
    assert value.startswith("150 of 6000 (2.50 %)") and run_all.JUDGED[name] is False
    assert (ROW, "0 of 3000 (0.00 %) in 1 of 2 runs", "baseline") in rows
