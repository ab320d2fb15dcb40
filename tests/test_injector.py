"""The HIL's fault injector, frame by frame: each fault does exactly its one thing."""

from __future__ import annotations

import can
import numpy as np
import pytest

from cacc.contract import AccelSetpoint, Codec, RadarTarget, V2vState
from cacc.errors import FrameError
from cacc.faults import Fault
from cacc_hil.world.injector import FLOOD_ID, Injector

CODEC = Codec()
RADAR = CODEC.frame_id("RADAR_TARGET")
CODEC_SETPOINT = AccelSetpoint(2, True, False, 0.5)


def inj(**kw) -> Injector:  # type: ignore[no-untyped-def]
    f = Fault(**{"vehicle": 1, "start": 1.0, "duration": 1.0, **kw})
    return Injector((f,), CODEC, np.random.default_rng(0))


def msg(n: int) -> can.Message:
    return can.Message(arbitration_id=RADAR, is_extended_id=False,
                       data=CODEC.encode("RADAR_TARGET", RadarTarget(True, 20.0 + n, 0.0), n))


@pytest.mark.parametrize("kind, reason", [("corrupt_crc", "crc"), ("wrong_length", "length")])
def test_payload_faults_make_the_decoder_reject_with_their_reason(kind, reason):
    i = inj(kind=kind, frame="RADAR_TARGET")
    data = i.payload(0, "RADAR_TARGET", msg(1).data, 1.5)
    with pytest.raises(FrameError) as e:
        CODEC.decode(RADAR, data)
    assert e.value.reason == reason
    assert i.payload(0, "RADAR_TARGET", bytes(msg(1).data), 2.5) == bytes(msg(1).data)  # over


def test_out_of_range_keeps_a_valid_crc():
    i = inj(kind="out_of_range", frame="RADAR_TARGET", signal="spacing")
    with pytest.raises(FrameError) as e:
        CODEC.decode(RADAR, i.payload(0, "RADAR_TARGET", msg(1).data, 1.5))
    assert e.value.reason == "range"


def test_only_the_named_vehicle_frame_and_window():
    i = inj(kind="corrupt_crc", frame="RADAR_TARGET")
    d = bytes(msg(1).data)
    assert i.payload(1, "RADAR_TARGET", d, 1.5) == d  # vehicle 2
    assert i.payload(0, "IMU_ACCEL", d, 1.5) == d  # another frame
    assert i.payload(0, "RADAR_TARGET", d, 0.9) == d  # before the start
    assert i.touched == [0]


def test_drop_duplicate_delay_reorder():
    drop = inj(kind="drop", frame="RADAR_TARGET")
    assert drop.route(0, "RADAR_TARGET", msg(1), 1.5) == []
    dup = inj(kind="duplicate", frame="RADAR_TARGET")
    assert len(dup.route(0, "RADAR_TARGET", msg(1), 1.5)) == 2
    late = inj(kind="delay", frame="RADAR_TARGET", delay=0.2)
    m = msg(1)
    assert late.route(0, "RADAR_TARGET", m, 1.5) == []
    assert late.due(0, 1.6) == [] and late.due(0, 1.7) == [(0, m)]
    swap = inj(kind="reorder", frame="RADAR_TARGET")
    a, b = msg(1), msg(2)
    assert swap.route(0, "RADAR_TARGET", a, 1.5) == []
    assert swap.route(0, "RADAR_TARGET", b, 1.51) == [b, a]


def test_counter_repeat_and_jump():
    rep = inj(kind="counter_repeat", frame="RADAR_TARGET")
    assert [rep.counter(0, "RADAR_TARGET", c, 1.5) for c in (4, 5, 6)] == [4, 4, 4]
    jump = inj(kind="counter_jump", frame="RADAR_TARGET", step=3)
    assert [jump.counter(0, "RADAR_TARGET", c, 1.5) for c in (4, 5, 6)] == [6, 9, 12]


def test_stuck_and_offset_values():
    stuck = inj(kind="stuck", frame="V2V_IN", signal="speed")
    first = stuck.value(0, "V2V_IN", V2vState(1, 10.0, 0.5, 0.5), 1.5)
    later = stuck.value(0, "V2V_IN", V2vState(2, 12.0, 0.7, 0.6), 1.6)
    assert first.speed == later.speed == 10.0 and later.seq_nr == 2 and later.accel == 0.7
    off = inj(kind="offset", frame="RADAR_TARGET", signal="spacing", offset=8.0)
    assert off.value(0, "RADAR_TARGET", RadarTarget(True, 20.0, 0.0), 1.5).spacing == 28.0


def test_flood_and_error_frames_at_their_period():
    flood = inj(kind="flood", period=0.01)
    sent = flood.due(0, 1.0) + flood.due(0, 1.095)
    assert len(sent) == 10 and all(m.arbitration_id == FLOOD_ID and k == 0 for k, m in sent)
    err = inj(kind="error_frames", period=0.5)
    assert all(m.is_error_frame for _k, m in err.due(0, 1.6))


def test_radio_and_setpoint_faults():
    loss = inj(kind="v2v_loss")
    assert loss.radio(0, 1.5) == (True, 0.0) and loss.radio(0, 2.5) == (False, 0.0)
    lat = inj(kind="v2v_latency", delay=0.2)
    assert lat.radio(0, 1.5) == (False, 0.2)
    sp = inj(kind="corrupt_crc", frame="ACC_SETPOINT")
    data = CODEC.encode("ACC_SETPOINT", CODEC_SETPOINT, 1)
    with pytest.raises(FrameError):
        CODEC.decode(CODEC.frame_id("ACC_SETPOINT"), sp.setpoint(0, data, 1.5))  # type: ignore[arg-type]
    assert inj(kind="drop", frame="ACC_SETPOINT").setpoint(0, data, 1.5) is None

