"""Each daemon's engagement on the scenario's tick grid, and when a tick's lag is the bus's.

The VM stage once failed paper-5's agreement (vehicle 1: 0.161 m/s^2, ||e_1||_2 0.8608
against 0.8548) with every setpoint on time: the simulation, engaging vehicle 1 one tick
later, gives 0.145 m/s^2 and 0.8604. A daemon engages at the first tick that finds the
engage frame; the report now reads that tick off the daemon's log and judges it against the
frame's bus stamp.
"""

from __future__ import annotations

import logging
from types import SimpleNamespace

import numpy as np
import pytest

from cacc.contract import channel_name
from cacc.modes import Code
from cacc_hil.report import acceptance
from cacc_hil.report.engagement import HOP, Engagement, engage_tick, engagements, frame_time
from caccd.logs import LOGGER

from .harness import Harness
from .reporttools import daemon_log, mode

TS = 0.01


class Lines(logging.Handler):
    def __init__(self) -> None:
        super().__init__()
        self.fields: list[dict] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.fields.append({"event": record.getMessage(), **getattr(record, "fields", {})})


def test_the_mode_line_carries_the_ticks_deadline_however_late_the_tick_ran():
    h, lines, level = Harness(), Lines(), LOGGER.level
    LOGGER.addHandler(lines)
    LOGGER.setLevel(logging.INFO)
    try:
        h.step(3)
        h.script.engage = True
        h.clock.t += 0.004  # this wake-up comes 4 ms after its deadline
        h.step()
    finally:
        LOGGER.removeHandler(lines)
        LOGGER.setLevel(level)
        h.close()
    engaged = [f for f in lines.fields if f.get("code") == Code.DRIVER_ENGAGE.value]
    assert len(engaged) == 1
    assert h.svc.t0 is not None
    due = h.svc.t0 + engaged[0]["tick"] * h.cfg.ts
    assert float(engaged[0]["due_mono"]) == pytest.approx(due, abs=1e-6)
    assert float(engaged[0]["due_mono"]) == pytest.approx(h.clock.t - 0.004, abs=1e-6)


def change(code: str, due: float | None = None, wall: float | None = None):
    return mode("CACC", Code(code), wall, due_mono=due)


@pytest.mark.parametrize(("changes", "scale", "expected"), [
    ([change("INPUTS_VALID", 99.0), change("DRIVER_ENGAGE", 100.0)], 1.0, 0),
    ([change("DRIVER_ENGAGE", 100.01)], 1.0, 1),
    ([change("DRIVER_ENGAGE", 100.0 + 3 * TS * 20)], 20.0, 3),  # a time-scaled stage
    ([change("DRIVER_ENGAGE", 100.0 - 0.02)], 1.0, -2),
    ([change("DRIVER_ENGAGE", None, wall=5000.0123)], 1.0, 1),  # an old log: the wall stamp
    ([change("DRIVER_ENGAGE", None, wall=4999.9998)], 1.0, 0),  # ms-rounded, just before
    ([change("DRIVER_ENGAGE", 100.01), change("DRIVER_ENGAGE", 101.0)], 1.0, 1),  # the first
    ([change("INPUTS_VALID", 99.0)], 1.0, None),
    ([], 1.0, None),
])
def test_the_engage_tick_comes_from_the_deadline_or_else_the_wall_stamp(changes, scale,
                                                                         expected):
    def to_scenario(wall: float) -> float:
        return (wall - 5000.0) / scale

    assert engage_tick(changes, 100.0, to_scenario, TS, scale) == expected


def test_without_the_hils_start_or_a_stamp_the_tick_is_unknown():
    assert engage_tick([change("DRIVER_ENGAGE", 100.0)], None, None, TS, 1.0) is None


@pytest.mark.parametrize(("stamps", "expected", "found"), [
    ([-0.0212, -0.0012, 0.0188], 0, -0.0012),  # the previous HMI frame came 20 ms earlier
    ([-0.0212, 0.0022, 0.0188], 0, 0.0022),  # published late: after the tick
    ([0.4788, 0.4988, 0.5188], 50, 0.4988),
    ([-0.0212], 0, None),
    ([], 0, None),
])
def test_the_engage_frame_is_the_first_hmi_frame_of_its_slot(stamps, expected, found):
    got = frame_time(np.array(stamps), expected, TS)
    assert got == (None if found is None else pytest.approx(found))


@pytest.mark.parametrize(("tick", "frame_t", "ok", "latest"), [
    (0, -0.0013, True, 0),  # on time, read on time
    (1, -0.0013, False, 0),  # on time, yet a tick late: the daemon's fault
    (1, -0.0012 + 1.5 * HOP, True, 1),  # reached the bus after the tick less HOP
    (1, 0.0022, True, 1),  # reached it after the tick
    (2, 0.0022, False, 1),  # two ticks for a frame one tick late
    (2, 0.0095, True, 2),
    (-1, -0.0013, False, 0),  # before the press
    (None, -0.0013, False, 0),  # never engaged
    (0, None, True, 0),  # no recording: only the expected tick passes
    (1, None, False, 0),
])
def test_a_tick_late_passes_only_when_the_frame_came_too_late_for_the_tick(tick, frame_t,
                                                                           ok, latest):
    e = Engagement(1, tick, 0, frame_t, TS)
    assert (e.ok, e.latest) == (ok, latest)
    assert e.model_tick() == (0 if tick is None else tick)
    assert ("as expected" in e.text()) == (tick == 0)
    if not ok:
        assert "HIL published it late" not in e.text()


def test_the_acceptance_names_an_engagement_it_cannot_explain():
    judged = engagements([0, 1, 1], [-0.0013, -0.0013, 0.0022], 0, TS)
    modes = daemon_log([mode("STANDBY", Code.INPUTS_VALID), mode("CACC", Code.DRIVER_ENGAGE)])
    report = SimpleNamespace(daemons={channel_name(i): modes for i in (1, 2, 3)},
                             engagements=[e.row() for e in judged])
    problems = acceptance.engaged_in_cacc(report)  # type: ignore[arg-type]
    assert len(problems) == 1
    assert problems[0].startswith("vehicle 2: engaged at tick 1, 1 tick late")
    assert "not explained by the bus" in problems[0]
