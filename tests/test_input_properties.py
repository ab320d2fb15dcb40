"""Properties of the daemon's input path and tick, under arbitrary frames and sequences.

Whatever arrives (well-formed frames with any values, any bytes under our IDs, any IDs,
error and remote frames) in whatever order and timing, with ticks missed or not:

* nothing raises out of the receive path or the tick (no listener error is even counted);
* every setpoint is finite and inside [accel_min, accel_max];
* the predictor's histories (predecessor inputs, own commands) hold only finite values.
"""

from __future__ import annotations

import dataclasses
import math

import can
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cacc.contract import FRAME_TYPES, Codec
from cacc.errors import FrameError
from cacc.modes import Mode
from caccd.step import DaemonState, Sample, make_context, tick_in_place

from .harness import Harness

CODEC = Codec()
OURS = [n for n in CODEC.received_by("CACC")]
KIND = {name: kind for kind in FRAME_TYPES for name in kind.MESSAGES}  # type: ignore[attr-defined]

anything = st.floats(allow_nan=True, allow_infinity=True, width=64)


@st.composite
def well_formed(draw: st.DrawFn) -> can.Message | None:
    """A frame the codec could have made, from any values (clamped; non-finite refused)."""
    name = draw(st.sampled_from(OURS))
    kind = KIND[name]
    values = {}
    for f in dataclasses.fields(kind):
        if f.type in ("bool", bool):
            values[f.name] = draw(st.booleans())
        elif f.type in ("int", int):
            values[f.name] = draw(st.integers(0, 255))
        else:
            values[f.name] = draw(anything)
    try:
        data = CODEC.encode(name, kind(**values), draw(st.integers(0, 14)))
    except FrameError:
        return None
    return can.Message(arbitration_id=CODEC.frame_id(name), is_extended_id=False, data=data)


raw_ours = st.builds(lambda i, d: can.Message(arbitration_id=CODEC.frame_id(i),
                                              is_extended_id=False, data=d),
                     st.sampled_from(OURS), st.binary(max_size=8))
raw_any = st.builds(lambda i, d, e, r: can.Message(arbitration_id=i, is_extended_id=False,
                                                   data=d, is_error_frame=e,
                                                   is_remote_frame=r and not e),
                    st.integers(0, 0x7FF), st.binary(max_size=8), st.booleans(), st.booleans())
frame = st.one_of(well_formed(), raw_ours, raw_any)
event = st.one_of(
    st.tuples(st.just("frame"), frame),
    st.tuples(st.just("good"), st.just(None)),  # one cycle of good sensor frames
    st.tuples(st.just("tick"), st.integers(0, 8)),  # a tick, after this many missed slots
    st.tuples(st.just("engage"), st.booleans()),
    # what the good sensor frames say: far, close, fast, braking predecessor ...
    st.tuples(st.just("spacing"), st.floats(0.5, 150.0)),
    st.tuples(st.just("pred_speed"), st.floats(0.0, 40.0)),
    st.tuples(st.just("pred_input"), st.floats(-8.0, 8.0)),
)


def check(h: Harness) -> None:
    lim = h.cfg.limits
    out = h.outputs[-1]
    assert math.isfinite(out.command)
    assert lim.accel_min <= out.command <= lim.accel_max
    ctrl = h.svc.state.ctrl
    assert np.all(np.isfinite(ctrl.pred._buf))
    assert np.all(np.isfinite(ctrl.ego.window()))
    assert math.isfinite(ctrl.command)
    assert h.svc._listener_errors == 0


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(event, min_size=1, max_size=120), st.booleans())
def test_arbitrary_frame_sequences_never_escape_the_envelope(events, engaged_first):
    h = Harness()
    try:
        if engaged_first:
            h.engage()
        for what, arg in events:
            if what == "frame":
                if arg is not None:
                    h.svc.on_message(arg)
            elif what == "good":
                for msg in h.script.cycle():
                    h.svc.on_message(msg)
            elif what in ("engage", "spacing", "pred_speed", "pred_input"):
                setattr(h.script, what, arg)
            else:
                h.step(sensors=False, missed=arg)
                check(h)
        h.step(sensors=False)
        check(h)
    finally:
        h.close()


def _dbc(name: str, signal: str) -> st.SearchStrategy[float]:
    lo, hi = CODEC.signal_range(name, signal)
    return st.floats(lo, hi, allow_nan=False)


samples = st.builds(
    lambda tick, missed, radar, wheel, imu, v2v, idx, hmi: Sample(tick, missed, radar, wheel,
                                                                   imu, v2v, idx, hmi),
    st.integers(0, 10**6), st.integers(0, 50),
    st.none() | st.builds(KIND["RADAR_TARGET"], st.booleans(),
                          _dbc("RADAR_TARGET", "Spacing"), _dbc("RADAR_TARGET", "RelSpeed")),
    st.none() | st.builds(KIND["WHEEL_SPEED"], _dbc("WHEEL_SPEED", "RearAxleSpeed")),
    st.none() | st.builds(KIND["IMU_ACCEL"], _dbc("IMU_ACCEL", "LongAccel")),
    st.none() | st.builds(KIND["V2V_IN"], st.integers(0, 255), _dbc("V2V_IN", "Speed"),
                          _dbc("V2V_IN", "Accel"), _dbc("V2V_IN", "Input")),
    st.none() | st.integers(-10**6, 10**6),
    st.none() | st.builds(KIND["DRIVER_HMI"], st.booleans(), st.booleans(), st.booleans(),
                          st.floats(0, 100)),
)


@settings(max_examples=300, deadline=None)
@given(st.lists(samples, min_size=1, max_size=60))
def test_the_tick_keeps_any_decodable_inputs_in_the_envelope(seq):
    h = Harness()
    try:
        ctx = make_context(h.cfg, h.svc.ctx.ctrl)
        state = DaemonState(ctrl=h.svc.state.ctrl)
        lim = h.cfg.limits
        for s in seq:
            out = tick_in_place(ctx, state, s)
            assert math.isfinite(out.command) and lim.accel_min <= out.command <= lim.accel_max
            assert isinstance(out.mode, Mode)
            assert np.all(np.isfinite(state.ctrl.ego.window()))
    finally:
        h.close()


@settings(max_examples=100, deadline=None)
@given(st.floats(0.5, 150.0), st.floats(0.0, 40.0), st.floats(-8.0, 8.0),
       st.lists(st.integers(0, 3), min_size=20, max_size=80))
def test_sustained_extreme_inputs_saturate_but_never_exceed(spacing, pred_speed, pred_input,
                                                           missed):
    h = Harness()
    try:
        # set before engaging: a sudden jump would be (rightly) an implausible radar
        h.script.spacing, h.script.pred_speed, h.script.pred_input = (spacing, pred_speed,
                                                                      pred_input)
        h.engage()
        for m in missed:
            h.step(missed=m)
            check(h)
    finally:
        h.close()


@pytest.mark.parametrize("spacing, limit", [(150.0, "accel_max"), (0.5, "accel_min")])
def test_the_envelope_is_reached_so_the_properties_can_fail(spacing, limit):
    h = Harness()
    try:
        h.script.spacing = spacing  # far too far: full acceleration; too close: full braking
        h.engage()
        h.step(40)
        assert h.outputs[-1].mode is Mode.CACC
        assert h.outputs[-1].command == getattr(h.cfg.limits, limit)
    finally:
        h.close()
