"""The daemon's input path: E2E sequence checks, bad frames, plausibility, freshness, V2V."""

from __future__ import annotations

import dataclasses
import math

import can
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cacc.config import load_config
from cacc.contract import Codec, ImuAccel, RadarTarget, V2vState, WheelSpeed
from cacc.control import PredecessorHistory
from cacc.modes import Code, Reason
from caccd.inputs import Inputs, V2vAlignment

from .conftest import CONFIG

CFG = load_config(CONFIG / "vehicle1.yaml")
CODEC = Codec()
RADAR = CODEC.frame_id("RADAR_TARGET")
V2V = CODEC.frame_id("V2V_IN")


def make() -> Inputs:
    return Inputs(CFG, CODEC, PredecessorHistory(15))


def radar(counter: int, spacing: float = 20.0) -> bytes:
    return CODEC.encode("RADAR_TARGET", RadarTarget(True, spacing, 0.0), counter)


def test_repeated_counter_is_no_new_data():
    inp = make()
    inp.on_frame(RADAR, radar(1), now=0.0)
    inp.on_frame(RADAR, radar(1, spacing=20.5), now=0.04)
    assert inp.radar.value.spacing == 20.0 and inp.radar.rx_time == 0.0
    assert inp.radar.counts["repeated"] == 1
    assert not inp.radar.fresh(0.06)  # kept ageing: 60 ms > 50 ms timeout


def test_a_counter_behind_the_newest_is_an_old_frame():
    inp = make()
    for c, t in ((3, 0.0), (5, 0.01), (4, 0.012)):  # 4 arrives after 5: reordered
        inp.on_frame(RADAR, radar(c, spacing=20.0 + c * 0.01), t)
    assert inp.radar.counter == 5 and inp.radar.value.spacing == 20.05
    assert inp.radar.counts["reordered"] == 1 and inp.radar.counts["lost"] == 1


def test_after_a_timeout_any_new_counter_resynchronises_a_repeated_one_never():
    inp = make()
    inp.on_frame(RADAR, radar(3), 0.0)
    inp.on_frame(RADAR, radar(3), 0.2)  # a frozen counter stays no new data
    assert inp.radar.rx_time == 0.0 and not inp.radar.fresh(0.2)
    inp.on_frame(RADAR, radar(12), 0.21)  # 9 steps "behind", but the radar had timed out
    assert inp.radar.counter == 12 and inp.radar.rx_time == 0.21


def test_a_spacing_jump_is_implausible_until_the_radar_times_out():
    inp = make()
    inp.on_frame(RADAR, CODEC.encode("RADAR_TARGET", RadarTarget(True, 20.0, -2.0), 0), 0.0)
    # 10 ms at -2 m/s: 19.98 m expected; 19.5 is within the 1 m jump limit, 28 is not
    inp.on_frame(RADAR, CODEC.encode("RADAR_TARGET", RadarTarget(True, 19.5, -2.0), 1), 0.01)
    assert inp.radar.value.spacing == 19.5
    for c, t in ((2, 0.02), (3, 0.03), (4, 0.04)):
        inp.on_frame(RADAR, CODEC.encode("RADAR_TARGET", RadarTarget(True, 28.0, -2.0), c), t)
    assert inp.radar.counts["implausible"] == 3 and not inp.radar.fresh(0.04)
    assert inp.radar.problem(0.04).code is Code.RADAR_INVALID
    inp.on_frame(RADAR, CODEC.encode("RADAR_TARGET", RadarTarget(True, 28.0, -2.0), 5), 0.07)
    assert inp.radar.value.spacing == 28.0  # timed out (60 ms): the new target is taken


@pytest.mark.parametrize(("target_id", "taken"), [(1, False), (2, True)])
def test_a_jump_under_another_target_id_is_another_vehicle_not_a_glitch(target_id, taken):
    inp = make()
    inp.on_frame(RADAR, CODEC.encode("RADAR_TARGET", RadarTarget(True, 30.0, 0.0, 1), 0), 0.0)
    inp.on_frame(RADAR, CODEC.encode("RADAR_TARGET", RadarTarget(True, 12.0, -1.0, target_id),
                                     1), 0.01)
    assert (inp.radar.value.spacing == 12.0) is taken
    assert inp.radar.counts.get("implausible", 0) == (0 if taken else 1)


def test_counter_jump_counts_lost_frames_and_wraps_at_15():
    inp = make()
    inp.on_frame(RADAR, radar(13), 0.0)
    inp.on_frame(RADAR, radar(2), 0.01)  # 14, 0, 1 lost
    assert inp.radar.counts["lost"] == 3 and inp.radar.value is not None


def test_consecutive_bad_frames_invalidate_until_a_good_one():
    inp = make()
    inp.on_frame(RADAR, radar(0), 0.0)
    bad = bytearray(radar(1))
    bad[3] ^= 0x10
    for i in range(CFG.timeouts.bad_frames):
        assert inp.radar.fresh(0.001 * i)
        inp.on_frame(RADAR, bytes(bad), 0.001 * i)
    assert not inp.radar.fresh(0.004) and inp.radar.counts["crc"] == 3
    assert inp.radar.problem(0.004).code is Code.RADAR_INVALID
    inp.on_frame(RADAR, radar(2), 0.005)
    assert inp.radar.fresh(0.005)


def test_wrong_length_and_foreign_frames():
    inp = make()
    inp.on_frame(RADAR, radar(0)[:6], 0.0)
    inp.on_frame(0x7FF, b"\x00" * 8, 0.0)
    inp.on_frame(CODEC.frame_id("ACC_SETPOINT"), b"\x00" * 8, 0.0)  # ours to send, not read
    assert inp.radar.counts["length"] == 1 and inp.foreign == 2


def test_physically_implausible_values_are_rejected():
    inp = make()
    wheel = CODEC.frame_id("WHEEL_SPEED")
    inp.on_frame(wheel, CODEC.encode("WHEEL_SPEED", WheelSpeed(149.0), 0), 0.0)
    assert inp.wheel.value is not None  # 149 rad/s * 0.3 m = 44.7 m/s, within 45
    big = Inputs(dataclasses.replace(CFG, wheel_radius=0.4), CODEC, PredecessorHistory(15))
    big.on_frame(wheel, CODEC.encode("WHEEL_SPEED", WheelSpeed(-150.0), 1), 0.0)
    assert big.wheel.counts["implausible"] == 1  # 60 m/s backwards
    inp.on_frame(CODEC.frame_id("IMU_ACCEL"), CODEC.encode("IMU_ACCEL", ImuAccel(19.0), 0), 0.0)
    assert inp.imu.value is None and inp.imu.counts["implausible"] == 1


def test_freshness_follows_the_timeout():
    inp = make()
    inp.on_frame(RADAR, radar(0), 0.0)
    assert inp.radar.fresh(0.05) and not inp.radar.fresh(0.0501)
    assert inp.radar.problem(0.2) == Reason(Code.RADAR_TIMEOUT, "radar timeout (200 ms)")
    assert make().radar.problem(0.0).code is Code.RADAR_NEVER_RECEIVED


def v2v(seq: int, u: float, counter: int) -> bytes:
    return CODEC.encode("V2V_IN", V2vState(seq % 256, 10.0, 0.0, u), counter)


def test_v2v_is_placed_by_sequence_across_the_8_bit_wrap():
    inp = make()
    for n in range(250, 270):
        inp.tick = n + 2  # arrives 2 ticks after it was sent
        inp.on_frame(V2V, v2v(n, n / 100, n), 0.01 * (n - 250))
    cur = inp.align.current(270 + 2)
    assert cur == 270
    np.testing.assert_allclose(inp.pred.window(cur)[:5], [2.69, 2.68, 2.67, 2.66, 2.65],
                               atol=5e-4)


def test_v2v_jitter_does_not_move_the_alignment():
    al = V2vAlignment(CODEC.modulo("V2V_IN", "SeqNr"))
    for n in range(50):
        al.arrived(n, n + 2 + (n % 3 == 0))  # every third frame one tick late
    assert al.offset == 2


def test_v2v_returning_after_loss_resets_history():
    inp = make()
    for n in range(5):
        inp.tick = n
        inp.on_frame(V2V, v2v(n, 1.0, n), 0.01 * n)
    inp.tick = 200
    inp.on_frame(V2V, v2v(100, 2.0, 5), 2.0)  # stale gap: new alignment, fresh history
    assert inp.align.offset == 100
    assert inp.pred.window(inp.align.current(200))[0] == 2.0


@settings(max_examples=300)
@given(frames=st.lists(st.tuples(st.sampled_from([RADAR, V2V, 0x120, 0x130, 0x300, 0x7FF]),
                                 st.binary(min_size=0, max_size=8)), max_size=40))
def test_arbitrary_frames_never_raise_or_poison_the_history(frames):
    inp = make()
    for i, (fid, data) in enumerate(frames):
        inp.tick = i
        inp.on_message(can.Message(arbitration_id=fid, data=data, is_extended_id=False), i * 0.01)
    for ch in inp.channels:
        if ch.value is not None:
            assert all(math.isfinite(float(getattr(ch.value, f.name)))
                       for f in dataclasses.fields(ch.value))
    assert np.all(np.isfinite(inp.pred.window(len(frames))))
