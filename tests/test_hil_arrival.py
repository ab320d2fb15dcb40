"""The HIL's drive-by-wire acts on a setpoint at the instant it reached the bus (the
interface's timestamp), not at the instant the HIL process got around to reading it."""

from __future__ import annotations

import time
import uuid

import can
import pytest

from cacc.contract import AccelSetpoint, Codec
from cacc.scenario import load_scenario
from cacc_hil.hil import Hil
from cacc_hil.world.dbw import DbwEvent

CODEC = Codec()
SP = CODEC.frame_id("ACC_SETPOINT")


@pytest.fixture
def hil():  # type: ignore[no-untyped-def]
    sc = load_scenario("experiment-2")
    buses = [can.Bus(interface="virtual", channel=f"a-{uuid.uuid4().hex}")]
    h = Hil(sc, buses)
    h.world.t_start = h.clock() - 1.0  # running for a second: commands reach the plant
    yield h
    for b in buses:
        b.shutdown()


def setpoint(u: float, counter: int, age: float | None) -> can.Message:
    """A setpoint whose timestamp says it reached the bus ``age`` wall seconds ago (None: an
    interface that stamps nothing)."""
    data = CODEC.encode("ACC_SETPOINT", AccelSetpoint(2, True, False, u), counter)
    stamp = 0.0 if age is None else time.time() - age
    return can.Message(arbitration_id=SP, data=data, is_extended_id=False, timestamp=stamp)


@pytest.mark.parametrize(("age", "back"), [
    (0.004, 0.004),  # read 4 ms late: acts 4 ms earlier than read
    (0.0, 0.0),
    (None, 0.0),  # no timestamp: the reading time
    (-0.5, 0.0),  # a stamp from the future (a clock step): the reading time
    (0.03, 0.03),  # this process stalled for three ticks: still the bus time
    (0.5, 0.0),  # older than the drive-by-wire's timeout: not trusted, the reading time
])
def test_a_setpoint_acts_from_its_bus_time(hil, age, back):  # type: ignore[no-untyped-def]
    before = hil.clock()
    hil.on_message(0, setpoint(1.0, 0, age))
    after = hil.clock()
    (when, value), = hil.world.plant._pending[1]
    delay = hil.world.plant.delay[1]
    t0 = hil.world.t_start
    assert value == pytest.approx(1.0)
    assert before - t0 - back - 1e-3 <= when - delay <= after - t0 - back + 1e-3


def test_bus_times_never_run_backwards(hil):  # type: ignore[no-untyped-def]
    """A frame stamped before what the drive-by-wire has already acted on (a deadline it
    reached first) acts at that instant, not before: the plant's inputs stay in order."""
    hil.on_message(0, setpoint(1.0, 0, 0.0))
    hil.on_message(0, setpoint(-1.0, 1, 0.008))  # stamped 8 ms before the first one
    (t1, u1), (t2, u2) = hil.world.plant._pending[1]
    assert (u1, u2) == (pytest.approx(1.0), pytest.approx(-1.0))
    assert t2 >= t1


@pytest.mark.parametrize(("read_after", "age", "fell_back"), [
    (0.055, 0.045, False),  # the HIL stalled 55 ms; the frame came 10 ms after the first
    (0.055, 0.0, True),  # it really came 55 ms after the first: stale
])
def test_a_stalled_hil_judges_freshness_by_the_bus_time(read_after, age, fell_back):
    """The emulated ECU has a CPU of its own: a setpoint that reached the bus in time is
    fresh however late this process reads it."""
    now = [100.0]
    sc = load_scenario("experiment-2")
    bus = can.Bus(interface="virtual", channel=f"a-{uuid.uuid4().hex}")
    try:
        h = Hil(sc, [bus], clock=lambda: now[0])
        h.world.t_start = 99.0
        h.on_message(0, setpoint(1.0, 0, 0.0))
        now[0] += read_after
        h.on_message(0, setpoint(1.0, 1, age))
    finally:
        bus.shutdown()
    codes = [c for _, c, _ in h.world.followers[0].dbw.events]
    assert (DbwEvent.FALLBACK_STALE in codes) is fell_back
