"""The report's setpoint timing: when each setpoint reached the drive-by-wire after its
tick, the late ones with their cause, and a failed agreement naming those that came
before its worst moment."""

from __future__ import annotations

import numpy as np
import pytest

from cacc_hil.report import setpoints
from cacc_hil.report.acceptance import _late_before
from cacc_hil.report.tables import Agreement, LateSetpoint, SetpointTiming

TS = 0.01


@pytest.mark.parametrize(("t", "late_ms"), [
    (0.00049, 0.49),  # a normal setpoint: wake-up, tick, bus
    (1.00349, 3.49),
    (2.009, 9.0),  # nearly a whole tick late
    (2.9998, -0.2),  # stamped just before its tick: that tick's, on time
    (3.0, 0.0),
])
def test_lateness_after_the_newest_tick(t, late_ms):
    got = setpoints.lateness(np.array([t]), TS)[0]
    assert got * 1000 == pytest.approx(late_ms, abs=1e-6)


def test_a_channel_lists_its_late_setpoints_with_their_cause():
    t = np.arange(300) * TS + 0.0005
    t[[50, 51, 200]] += [0.006, 0.004, 0.0031]  # three late ones
    seen: list[tuple[float, float]] = []

    def cause(at: float, late: float) -> str:
        seen.append((at, late))
        return "machine froze" if at < 1.0 else "bench overload"

    row = setpoints.channel_timing(t, TS, cause)
    assert row.setpoints == 300 and row.late_count == 3
    assert [(s.t, s.ms, s.cause) for s in row.late] == [
        (0.5065, 6.5, "machine froze"), (0.5145, 4.5, "machine froze"),
        (2.0036, 3.6, "bench overload")]
    assert row.late_p50_ms == pytest.approx(0.5)
    assert row.late_max_ms == pytest.approx(6.5)
    assert len(seen) == 3


def test_only_the_most_late_are_listed_in_time_order():
    t = np.arange(1000) * TS + 0.0005
    extra = np.linspace(0.003, 0.009, 40)  # 40 late ones, later ones later
    t[100:140] += extra
    row = setpoints.channel_timing(t, TS, lambda _t, _l: "x")
    assert row.late_count == 40
    kept = row.late
    assert len(kept) == setpoints.LISTED
    assert [s.t for s in kept] == sorted(s.t for s in kept)
    assert min(s.ms for s in kept) >= 0.0005 * 1000 + 1000 * extra[-setpoints.LISTED] - 0.01


def test_an_empty_channel():
    row = setpoints.channel_timing(np.array([]), TS, lambda _t, _l: "x")
    assert row.setpoints == 0 and row.late == [] and row.late_max_ms is None


def test_the_window_before_the_worst_moment_includes_the_input_delay():
    row = timing([LateSetpoint(0.01, 6.0, "bench overload"),
                  LateSetpoint(0.25, 4.0, "machine froze"), LateSetpoint(5.0, 9.0, "other load")])
    # worst at 0.33 s, input delay 0.3 s: the plant had taken in setpoints up to 0.03 s
    assert setpoints.before_worst(row, 0.33, 0.3) == ["t = 0.01 s 6.0 ms (bench overload)"]
    assert setpoints.before_worst(row, 0.33, 0.0) == ["t = 0.25 s 4.0 ms (machine froze)"]


def timing(late: list[LateSetpoint]) -> SetpointTiming:
    return SetpointTiming(len(late), None, None, None, len(late), late)


class _Report:
    def __init__(self, timing: dict) -> None:  # type: ignore[type-arg]
        self.setpoints = timing


@pytest.mark.parametrize(("late", "says"), [
    ([LateSetpoint(0.01, 6.0, "bench overload")],
     "; |da| largest at t = 0.33 s, setpoints late before it: t = 0.01 s 6.0 ms "
     "(bench overload)"),
    ([], "; |da| largest at t = 0.33 s, no setpoint 3 ms late or more before it"),
])
def test_a_failed_agreement_names_the_late_setpoints_before_it(late, says):
    report = _Report({"vcan1": timing(late)})
    row = Agreement(1, 0.0, 0.0, 0.2, 0.33, 0.3)
    assert _late_before(report, row) == says  # type: ignore[arg-type]
