"""Every mapped signal, encoded through its profile and decoded back, is within half its
scaling step, over its whole DBC range: the sedan's inputs and setpoint through
``VehicleCodec``, the default profile's (our contract's) through ``Codec``."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from cacc import physical
from cacc.contract import Codec, DriverHmi, ImuAccel, RadarTarget, WheelSpeed
from cacc.modes import Mode
from cacc.profile import (
    AccelMap,
    Contract,
    DriverMap,
    RadarMap,
    SetpointMap,
    SignalRef,
    SpeedMap,
)
from cacc.profile_load import load_profile
from cacc.vehicle_codec import VehicleCodec

RADIUS = 0.3  # m
SEDAN = load_profile("sedan")
CODEC = VehicleCodec(SEDAN, RADIUS)


def span(ref: SignalRef, quantity: str) -> tuple[float, float, float]:
    """The signal's range and half its step, in SI."""
    f = physical.factor(quantity, ref.unit or "", RADIUS)
    lo, hi = float(ref.signal.minimum) * f, float(ref.signal.maximum) * f
    return min(lo, hi), max(lo, hi), 0.5 * float(ref.signal.scale) * abs(f) * (1 + 1e-9)


def within(ref: SignalRef, quantity: str) -> st.SearchStrategy[float]:
    lo, hi, _half = span(ref, quantity)
    return st.floats(lo, hi)


def round_trip(values: dict[str, Any]) -> dict[str, Any]:
    latest: dict[str, float] = {}
    for channel, frame_id, data in CODEC.encode_inputs(values, {}):
        latest.update(CODEC.decode(channel, frame_id, data).values)
    return {name: CODEC.build(name, latest) for name in values}


radar, speed = SEDAN.inputs["radar"], SEDAN.inputs["speed"]
accel, driver = SEDAN.inputs["accel"], SEDAN.inputs["driver"]
setpoint = SEDAN.setpoint
assert isinstance(radar, RadarMap) and isinstance(speed, SpeedMap)
assert isinstance(accel, AccelMap) and isinstance(driver, DriverMap) and driver.gas
assert isinstance(setpoint, SetpointMap)


@given(spacing=within(radar.spacing, "distance"),
       rel=within(radar.rel_speed, "speed"), valid=st.booleans())
def test_the_radar_target(spacing: float, rel: float, valid: bool) -> None:
    got = round_trip({"radar": RadarTarget(valid, spacing, rel)})["radar"]
    assert got.target_valid == valid
    assert abs(got.spacing - spacing) <= span(radar.spacing, "distance")[2]
    assert abs(got.rel_speed - rel) <= span(radar.rel_speed, "speed")[2]


@given(v=within(speed.signals[0], "speed"))
def test_the_speed_from_four_wheels(v: float) -> None:
    got = round_trip({"speed": WheelSpeed(v / RADIUS)})["speed"]
    assert abs(got.rear_axle_speed * RADIUS - v) <= span(speed.signals[0], "speed")[2]


@given(a=within(accel.signal, "accel"))
def test_the_acceleration(a: float) -> None:
    got = round_trip({"accel": ImuAccel(a)})["accel"]
    assert abs(got.long_accel - a) <= span(accel.signal, "accel")[2]


@given(button=st.sampled_from(["none", "engage", "cancel"]), brake=st.booleans(),
       gas=within(driver.gas, "percent"))
def test_the_driver(button: str, brake: bool, gas: float) -> None:
    # engage and cancel are values of one button signal: one at a time, as on the wheel
    sent = DriverHmi(button == "engage", button == "cancel", brake, gas)
    got = round_trip({"driver": sent})["driver"]
    assert dataclasses.replace(got, gas_pedal=sent.gas_pedal) == sent
    assert abs(got.gas_pedal - gas) <= span(driver.gas, "percent")[2]



@given(command=within(setpoint.accel, "accel"),
       engaged=st.booleans(), takeover=st.booleans(), counter=st.integers(0, 100))
def test_the_setpoint_and_its_bits(command: float, engaged: bool, takeover: bool,
                                   counter: int) -> None:
    _ch, _fid, data = CODEC.encode_setpoint(Mode.CACC, engaged, takeover, command, counter)
    got, bits, back = CODEC.decode_setpoint(data)
    assert back == counter % 16
    assert abs(got - command) <= span(setpoint.accel, "accel")[2]
    assert bits == {"engaged": float(engaged), "takeover": float(takeover)}


# -- the default profile: our contract's frames ----------------------------------------------

DEFAULT = load_profile("default")
CONTRACT = Codec()
assert isinstance(DEFAULT.setpoint, Contract)
MESSAGES = sorted({m.message for m in DEFAULT.inputs.values() if isinstance(m, Contract)}
                  | {DEFAULT.setpoint.message})


@pytest.mark.parametrize("name", MESSAGES)
@given(data=st.data())
def test_the_default_profile_through_the_contract(name: str, data: st.DataObject) -> None:
    spec = CONTRACT._by_name[name]
    kind, fields = spec.kind, dataclasses.fields(spec.kind)
    args: list[Any] = []
    for field, (_f, _sig, lo, hi) in zip(fields, spec.encoding, strict=True):
        if field.type in ("bool", bool):
            args.append(data.draw(st.booleans()))
        elif field.type in ("int", int):
            args.append(data.draw(st.integers(int(lo), int(hi))))
        else:
            args.append(data.draw(st.floats(lo, hi)))
    value = kind(*args)
    got = CONTRACT.decode(CONTRACT.frame_id(name), CONTRACT.encode(name, value, 3)).value
    for field, (_f, sig, _lo, _hi) in zip(fields, spec.encoding, strict=True):
        step = spec.message.get_signal_by_name(sig).scale
        sent, back = getattr(value, field.name), getattr(got, field.name)
        assert math.isclose(back, sent, abs_tol=0.5 * step * (1 + 1e-9)), (name, sig)
