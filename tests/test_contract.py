"""The bus contract: the DBC parses strictly and the codec round-trips, clamps and rejects."""

from __future__ import annotations

import contextlib
import shutil
import subprocess
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cacc.contract import (
    FRAME_TYPES,
    AccelSetpoint,
    CaccStatus,
    Codec,
    RadarTarget,
    V2vState,
    WheelSpeed,
    default_dbc_path,
    load_database,
)
from cacc.errors import FrameError

CODEC = Codec()
SAFETY = ["ACC_SETPOINT", "RADAR_TARGET", "WHEEL_SPEED", "IMU_ACCEL", "V2V_IN", "V2V_OUT",
          "DRIVER_HMI", "CACC_STATUS"]


def test_dbc_loads_strictly_and_defines_every_frame():
    db = load_database()
    names = {m.name for m in db.messages}
    for kind in FRAME_TYPES:
        assert set(kind.MESSAGES) <= names
    assert all(m.cycle_time for m in db.messages)


def test_cantools_dump_reads_cleanly():
    exe = shutil.which("cantools") or None
    cmd = [exe] if exe else [sys.executable, "-m", "cantools"]
    out = subprocess.run([*cmd, "dump", str(default_dbc_path())], capture_output=True,
                         text=True, check=True)
    assert "ACC_SETPOINT" in out.stdout and out.stderr == ""


@pytest.mark.parametrize("name", SAFETY)
def test_every_safety_frame_is_e2e_protected(name):
    assert CODEC.is_protected(name)


@pytest.mark.parametrize(
    "message,signal,resolution",
    [
        ("RADAR_TARGET", "Spacing", 0.01),  # m
        ("RADAR_TARGET", "RelSpeed", 0.01),  # m/s
        ("V2V_IN", "Speed", 0.01),
        ("V2V_IN", "Accel", 0.001),  # m/s^2
        ("V2V_IN", "Input", 0.001),
        ("IMU_ACCEL", "LongAccel", 0.001),
        ("ACC_SETPOINT", "AccelCmd", 0.001),
        ("WHEEL_SPEED", "RearAxleSpeed", 0.01 / 0.5),  # rad/s: 0.01 m/s up to a 0.5 m wheel
    ],
)
def test_resolution_does_not_disturb_the_loop(message, signal, resolution):
    sig = load_database().get_message_by_name(message).get_signal_by_name(signal)
    assert sig.scale <= resolution


@pytest.mark.parametrize(
    "name,value",
    [
        ("RADAR_TARGET", RadarTarget(True, 19.5, -1.0)),
        ("WHEEL_SPEED", WheelSpeed(33.333)),
        ("V2V_OUT", V2vState(255, 9.0, -1.5, -1.234)),
        ("ACC_SETPOINT", AccelSetpoint(2, True, False, -0.5)),
    ],
)
def test_round_trip_table(name, value):
    got = CODEC.decode(CODEC.frame_id(name), CODEC.encode(name, value, counter=5))
    assert got.name == name and got.counter == 5
    for field in value.__dataclass_fields__:
        assert getattr(got.value, field) == pytest.approx(getattr(value, field), abs=0.003)


@settings(max_examples=300)
@given(seq=st.integers(0, 255), speed=st.floats(0, 80), accel=st.floats(-16, 16),
       u=st.floats(-16, 16), counter=st.integers(0, 1000))
def test_v2v_round_trip_within_half_a_step(seq, speed, accel, u, counter):
    data = CODEC.encode("V2V_IN", V2vState(seq, speed, accel, u), counter)
    got = CODEC.decode(CODEC.frame_id("V2V_IN"), data)
    assert got.counter == counter % 15
    assert got.value.seq_nr == seq
    assert abs(got.value.speed - speed) <= 0.0025 + 1e-9
    assert abs(got.value.accel - accel) <= 0.0005 + 1e-9
    assert abs(got.value.input - u) <= 0.0005 + 1e-9


@given(x=st.floats(-1e6, 1e6))
def test_encode_clamps_to_the_dbc_range(x):
    got = CODEC.decode(CODEC.frame_id("ACC_SETPOINT"),
                       CODEC.encode("ACC_SETPOINT", AccelSetpoint(0, False, False, x)))
    lo, hi = CODEC.signal_range("ACC_SETPOINT", "AccelCmd")
    assert lo <= got.value.accel_cmd <= hi


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_encode_refuses_non_finite(bad):
    with pytest.raises(FrameError):
        CODEC.encode("ACC_SETPOINT", AccelSetpoint(0, False, False, bad))


def _flip(data: bytes, byte: int, bit: int) -> bytes:
    b = bytearray(data)
    b[byte] ^= 1 << bit
    return bytes(b)


GOOD = CODEC.encode("RADAR_TARGET", RadarTarget(True, 20.0, 0.5), 3)
RADAR_ID = CODEC.frame_id("RADAR_TARGET")


@pytest.mark.parametrize(
    "frame_id,data,reason",
    [
        (RADAR_ID, _flip(GOOD, 3, 2), "crc"),
        (RADAR_ID, _flip(GOOD, 0, 0), "crc"),
        (RADAR_ID, GOOD[:7], "length"),
        (0x7FF, GOOD, "unknown"),
        (CODEC.frame_id("V2V_IN"), GOOD, "crc"),  # masquerading: other data ID
    ],
)
def test_bad_frames_are_rejected_with_a_reason(frame_id, data, reason):
    with pytest.raises(FrameError) as info:
        CODEC.decode(frame_id, data)
    assert info.value.reason == reason


def test_counter_15_is_invalid():
    from e2e.p01 import e2e_p01_protect

    data = bytearray(GOOD)
    data[1] = (data[1] & 0xF0) | 0x0F
    e2e_p01_protect(data, 4368, increment_counter=False)
    with pytest.raises(FrameError) as info:
        CODEC.decode(RADAR_ID, bytes(data))
    assert info.value.reason == "counter"


def test_out_of_range_raw_value_is_rejected():
    from e2e.p01 import e2e_p01_protect

    data = bytearray(GOOD)
    data[2], data[3] = 0xFF, 0xFF  # spacing raw 65535 * 0.005 = 327.7 m > 300 m
    e2e_p01_protect(data, 4368, increment_counter=False)
    with pytest.raises(FrameError) as info:
        CODEC.decode(RADAR_ID, bytes(data))
    assert info.value.reason == "range"


@settings(max_examples=500)
@given(frame_id=st.sampled_from([*range(0x100, 0x320, 0x10), 0x311, 0x7FF]),
       data=st.binary(min_size=0, max_size=8))
def test_arbitrary_bytes_never_escape_as_other_exceptions(frame_id, data):
    with contextlib.suppress(FrameError):
        CODEC.decode(frame_id, data)


@settings(max_examples=300)
@given(kind=st.sampled_from(["ACC_SETPOINT", "V2V_OUT", "CACC_STATUS", "RADAR_TARGET"]),
       x=st.floats(-1e5, 1e5), flag=st.booleans(), n=st.integers(0, 2**16),
       counter=st.integers(0, 100))
def test_clamped_payload_equals_strict_encoding(kind, x, flag, n, counter):
    value = {
        "ACC_SETPOINT": AccelSetpoint(n % 8, flag, not flag, x),
        "V2V_OUT": V2vState(n % 256, x, x, -x),
        "CACC_STATUS": CaccStatus(n % 8, flag, *([flag] * 9), x, -x, n, n % 64),
        "RADAR_TARGET": RadarTarget(flag, x, x),
    }[kind]
    assert CODEC.encode(kind, value, counter) == CODEC.encode_strict(kind, value, counter)


@settings(max_examples=200)
@given(values=st.lists(st.tuples(st.sampled_from([-1.0, 0.0, 0.5]), st.booleans()),
                       min_size=1, max_size=12), counters=st.integers(0, 40))
def test_payload_cache_never_changes_a_byte(values, counters):
    shared = Codec()
    for n, (u, engaged) in enumerate(values):
        value = AccelSetpoint(2, engaged, False, u)
        fresh = Codec().encode("ACC_SETPOINT", value, counters + n)
        assert shared.encode("ACC_SETPOINT", value, counters + n) == fresh
