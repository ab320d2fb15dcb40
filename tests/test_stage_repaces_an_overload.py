"""A VM-stage run that overloaded after the guest's CPUs slowed under it is made again at the
scale they ask for then, once, and reported with the run it replaces (``pace.run_paced``);
every other run stands as it is."""

from __future__ import annotations

from typing import Any

import pytest

from cacc_hil.platform import pace
from cacc_hil.report.tables import Slip
from cacc_hil.suites.stage_record import ScenarioResult
from cacc_hil.suites.vcan_stage import _verdict

from .reporttools import scenario_result, stage

REFERENCE, BASE, CAP = 700.0, 12.0, 40.0
OVERLOAD = Slip("setpoints on vcan2", 15.19, 40.0, True, "bench overload")


def scripted(rates: list[float], outcomes: list[str]) -> tuple[Any, Any, list[Any]]:
    """A measure() that returns ``rates`` in turn and a run(scale, first) whose results are
    ``outcomes`` in turn: "pass", "overload" (failed with one) or "fail" (failed, no
    overload); ``calls`` records what was measured and run."""
    calls: list[Any] = []
    rate_iter, outcome_iter = iter(rates), iter(outcomes)

    def measure() -> pace.Pace:
        rate = next(rate_iter)
        calls.append(("measure", rate))
        return pace.time_scale_for(rate, REFERENCE, BASE, CAP)

    def run(scale: float, first: int) -> ScenarioResult:
        outcome = next(outcome_iter)
        calls.append(("run", scale, first))
        return scenario_result(
            attempt=first, time_scale=scale, wall_seconds=300.0 * scale / BASE,
            problems=[] if outcome == "pass" else [f"{outcome} at {scale:g}x"],
            overloads=[OVERLOAD] if outcome == "overload" else [])

    return measure, run, calls


@pytest.mark.parametrize(("rates", "outcomes", "runs", "scale", "replaced"), [
    # a passed run is never measured again, let alone repeated
    ([710.9], ["pass"], [(12.0, 0)], 12.0, None),
    # failed without an overload: the checks' failure stands
    ([710.9], ["fail"], [(12.0, 0)], 12.0, None),
    # overloaded, CPUs as fast as before: no larger scale, the overload stands
    ([710.9, 705.0], ["overload"], [(12.0, 0)], 12.0, None),
    # overloaded, CPUs slower but still at the reference: the base scale was right for them
    ([710.9, 700.0], ["overload"], [(12.0, 0)], 12.0, None),
    # a larger scale asked for (14x), but a drop of 13 %, within the idle guest's spread:
    # the measurement, not a slower machine, and the overload stands
    ([710.9, 620.0], ["overload"], [(12.0, 0)], 12.0, None),
    # just past the bound (below 80 % of the first rate): made again, at 15x
    ([710.9, 565.0], ["overload", "pass"], [(12.0, 0), (15.0, 1)], 15.0, 12.0),
    # ci13: 710.9 before paper-5, 310.7 after it; run again at 27.5x, and it passed
    ([710.9, 310.7], ["overload", "pass"], [(12.0, 0), (27.5, 1)], 27.5, 12.0),
    # the repeat overloads too: it fails, and there is no third run
    ([710.9, 310.7], ["overload", "overload"], [(12.0, 0), (27.5, 1)], 27.5, 12.0),
    # already at the cap: nothing larger to run at
    ([100.0, 50.0], ["overload"], [(40.0, 0)], 40.0, None),
])
def test_only_an_overload_the_cpus_slowed_under_is_made_again(rates, outcomes, runs, scale,
                                                              replaced):
    measure, run, calls = scripted(rates, outcomes)
    r = pace.run_paced(measure, run, BASE)
    assert [c[1:] for c in calls if c[0] == "run"] == runs
    assert [c[1] for c in calls if c[0] == "measure"] == rates
    assert r.pace is not None and r.time_scale == r.pace.time_scale == scale
    assert (None if r.replaced is None else r.replaced.time_scale) == replaced


def test_the_replaced_run_is_kept_with_both_rates():
    measure, run, _ = scripted([710.9, 310.7], ["overload", "pass"])
    r = pace.run_paced(measure, run, BASE)
    old = r.replaced
    assert old is not None and old.pace is not None and old.pace_after is not None
    assert old.pace.rate == 710.9 and old.pace_after.rate == 310.7
    assert r.pace is not None and r.pace.rate == 310.7
    assert old.overloads == [OVERLOAD] and old.problems == ["overload at 12x"]


def test_without_a_reference_nothing_is_measured_or_repeated():
    calls = []

    def run(scale: float, first: int) -> ScenarioResult:
        calls.append((scale, first))
        return scenario_result(attempt=first, time_scale=scale, problems=["x"],
                               overloads=[OVERLOAD])

    r = pace.run_paced(lambda: None, run, BASE)
    assert calls == [(BASE, 0)] and r.pace is None and r.pace_after is None


def _doc(result: ScenarioResult) -> Any:
    return stage({"paper-5": result})


@pytest.mark.parametrize(("outcomes", "code", "says"), [
    (["overload", "pass"], 0, "made again: the run at 12x had 1 overload(s), its CPUs at "
                              "710.9 rounds/s before it and 310.7 after (overload at 12x; "
                              "run0)"),
    (["overload", "overload"], 1, "paper-5: FAILED"),
])
def test_the_verdict_names_the_replaced_run(outcomes, code, says):
    measure, run, _ = scripted([710.9, 310.7], outcomes)
    got, text = _verdict(_doc(pace.run_paced(measure, run, BASE)))
    assert got == code and says in text
    assert "made again" in text


def test_the_verdict_says_when_it_was_not_made_again():
    measure, run, _ = scripted([710.9, 705.0], ["overload"])
    got, text = _verdict(_doc(pace.run_paced(measure, run, BASE)))
    assert got == 1
    assert ("CPUs at 705 rounds/s after the run, 710.9 before it: not slower by enough for "
            "a larger scale (pace.SLOWED), not made again") in text
