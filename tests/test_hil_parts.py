"""The HIL's pieces on their own: drive-by-wire, V2V radio, sensor model, driver script."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cacc.contract import AccelSetpoint, Codec, V2vState
from cacc.scenario import load_scenario
from cacc_hil.world.dbw import DbwEvent, DbwState, DriveByWire, contract_setpoints
from cacc_hil.world.model import World
from cacc_hil.world.radio import V2vRadio

CODEC = Codec()
SP = CODEC.frame_id("ACC_SETPOINT")


def setpoint(u: float, counter: int, engaged: bool = True) -> bytes:
    return CODEC.encode("ACC_SETPOINT", AccelSetpoint(2, engaged, False, u), counter)


def dbw() -> DriveByWire:
    return DriveByWire(*contract_setpoints(CODEC), timeout=0.05, coast_time=0.5,
                       fallback_decel=-3.0)


def test_valid_setpoints_are_applied():
    d = dbw()
    d.on_setpoint(SP, setpoint(-1.2, 0), 0.0)
    assert d.state is DbwState.ENGAGED
    assert d.output(0.01, driver=0.0, speed=10.0) == pytest.approx(-1.2)


def test_stale_setpoint_coasts_then_brakes_until_standstill():
    d = dbw()
    d.on_setpoint(SP, setpoint(1.0, 0), 0.0)
    assert d.output(0.05, 0.0, 10.0) == pytest.approx(1.0)
    assert d.output(0.051, 0.0, 10.0) == 0.0  # > 50 ms: coast
    assert d.state is DbwState.COAST
    assert d.output(0.552, 0.0, 10.0) == -3.0 and d.state is DbwState.BRAKE  # 0.051 + 0.5
    assert d.output(0.6, 0.0, 0.0) == 0.0  # stopped
    assert [(c, e) for _, c, e in d.events][-2:] == [
        (DbwEvent.FALLBACK_STALE, "fallback: setpoint stale (51 ms)"),
        (DbwEvent.FALLBACK_BRAKING, "fallback: braking")]


def test_corrupted_setpoints_make_it_fall_back():
    d = dbw()
    d.on_setpoint(SP, setpoint(1.0, 0), 0.0)
    bad = bytearray(setpoint(1.0, 1))
    bad[4] ^= 0x01
    for i in range(3):
        d.on_setpoint(SP, bytes(bad), 0.001 * (i + 1))
    assert d.output(0.004, 0.0, 10.0) == 0.0 and d.state is DbwState.COAST
    assert d.counts["crc"] == 3


def test_repeated_counter_is_not_fresh():
    d = dbw()
    d.on_setpoint(SP, setpoint(1.0, 4), 0.0)
    for i in range(1, 10):
        d.on_setpoint(SP, setpoint(2.0, 4), 0.01 * i)  # frozen sender
    assert d.counts["repeated"] == 9
    assert d.output(0.09, 0.0, 10.0) == 0.0 and d.state is DbwState.COAST


def test_fallback_is_latched_until_acknowledged():
    d = dbw()
    d.on_setpoint(SP, setpoint(1.0, 0), 0.0)
    d.output(0.2, 0.0, 10.0)
    d.on_setpoint(SP, setpoint(1.0, 1), 0.21)  # engaged again: ignored
    assert d.state is DbwState.COAST
    d.on_setpoint(SP, setpoint(0.0, 2, engaged=False), 0.22)
    assert d.state is DbwState.DRIVER
    d.on_setpoint(SP, setpoint(0.5, 3), 0.23)
    assert d.state is DbwState.ENGAGED and d.output(0.24, 0.0, 10.0) == 0.5


def v(seq: int) -> V2vState:
    return V2vState(seq % 256, 10.0, 0.0, 0.0)


def test_radio_delays_by_the_communication_delay():
    r = V2vRadio(delay=0.02)
    r.submit(v(1), 1.0)
    assert r.due(1.019) == [] and r.due(1.02) == [v(1)]


def test_radio_loss_is_seeded_and_near_its_rate():
    lost = []
    for _ in range(2):
        r = V2vRadio(0.02, loss=0.2, rng=np.random.default_rng(7))
        for i in range(5000):
            r.submit(v(i), i * 0.01)
        lost.append(r.lost)
    assert lost[0] == lost[1] and 850 < lost[0] < 1150


def test_radio_jitter_stays_within_its_bound():
    r = V2vRadio(0.02, jitter=0.01, rng=np.random.default_rng(1))
    for i in range(200):
        r.submit(v(i), 0.0)
    assert r.due(0.0199) == [] and len(r.due(0.0301)) == 200


# the world's parts need no bus: the world is a pure step (cacc_hil.world.model)
SC = load_scenario("experiment-2")


def test_sensor_model_noise_bias_quantum():
    sc = SC
    sensors = dataclasses.replace(sc.hil.sensors, noise=(0.0, 0.1, 0.0), bias=(0.5, 0.0, 0.0),
                                  quantum=(0.0, 0.0, 0.05))
    h = World(dataclasses.replace(sc, hil=dataclasses.replace(sc.hil, sensors=sensors)))
    assert h.sense(20.0, 0) == 20.5  # bias on spacing
    assert h.sense(0.123, 2) == pytest.approx(0.10)  # quantised accel
    speeds = np.array([h.sense(10.0, 1) for _ in range(2000)])
    assert abs(speeds.mean() - 10.0) < 0.01 and 0.09 < speeds.std() < 0.11


def test_noise_is_off_by_default():
    h = World(SC)
    assert [h.sense(1.2345, w) for w in range(3)] == [1.2345] * 3


def test_driver_script_engages_then_brakes():
    h = World(dataclasses.replace(SC, engage_tick=100, brake_tick=300))
    assert not h.driver(1.0).engage_request  # not running yet
    h.t_start = 0.0
    for t, engage, brake in [(0.0, False, False), (1.0, True, False), (1.299, True, False),
                             (1.3, False, False), (3.0, False, True)]:
        d = h.driver(t)
        assert (d.engage_request, d.brake_pedal) == (engage, brake), t


@pytest.mark.parametrize(("counters", "gap", "applied", "reordered"), [
    ([0, 1, 2], 0.01, 2, 0),  # in sequence
    ([0, 2, 1], 0.01, 2, 1),  # 1 came after 2: behind the newest, not applied
    ([5, 4], 0.01, 5, 1),
    ([5, 4], 0.06, 4, 0),  # after a timeout any counter starts a new sequence
    ([0, 7], 0.01, 7, 0),  # 6 lost: ahead, applied
])
def test_a_setpoint_behind_the_newest_is_not_applied(counters, gap, applied, reordered):
    d = dbw()
    for n, c in enumerate(counters):
        d.on_setpoint(SP, setpoint(float(c), c), n * gap)
    assert d.command == pytest.approx(float(applied))
    assert d.counts.get("reordered", 0) == reordered
