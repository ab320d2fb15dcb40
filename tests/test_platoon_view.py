"""The monitor's model (``cacc.platoon_view.PlatoonView``): a platoon's frames in, per vehicle
its mode and why, its radar, speed, setpoint, V2V age, tick figures and frame counts, the
mode changes in order, and the string-stability ratios over a window."""

from __future__ import annotations

import dataclasses
import math

import can
import pytest

from cacc.contract import AccelSetpoint, CaccStatus, Codec, RadarTarget, V2vState
from cacc.modes import Code, Mode
from cacc.platoon_view import Cause, PlatoonView

from .conftest import ROOT

CODEC = Codec()
LOG = ROOT / "tests" / "data" / "experiment-2-vcan1.log.gz"
STATUS = CaccStatus(mode=int(Mode.CACC), takeover_request=False, fault_radar=False,
                    fault_wheel_speed=False, fault_imu=False, fault_v2v_stale=False,
                    fault_v2v_implausible=False, fault_hmi=False, fault_deadline=False,
                    fault_send=False, fault_internal=False, wake_lateness_p99=0.5,
                    compute_p99=0.2, overrun_count=0, rx_count=0)
TARGET = RadarTarget(target_valid=True, spacing=19.0, rel_speed=-0.5)


def frame(name: str, value: object, counter: int) -> tuple[int, bytes]:
    return CODEC.frame_id(name), CODEC.encode(name, value, counter)


def test_a_recorded_run_gives_its_modes_frames_and_last_values():
    view = PlatoonView(["vcan1"])
    last: dict[str, object] = {}
    with can.LogReader(str(LOG)) as reader:
        for m in reader:
            view.on_frame(m.channel, m.timestamp, m.arbitration_id, bytes(m.data))
            last[CODEC.name_of(m.arbitration_id) or "?"] = CODEC.decode(
                m.arbitration_id, bytes(m.data)).value
    v = view.vehicles["vcan1"]
    assert [c.new for c in view.changes] == [Mode.OFF, Mode.STANDBY, Mode.CACC]
    assert [c.code for c in view.changes][1:] == [Code.INPUTS_VALID, Code.DRIVER_ENGAGE]
    assert view.unknown == 0 and v.mode is Mode.CACC
    assert all(not c.bad and not c.repeated and not c.lost for c in v.counts.values())
    assert v.counts["ACC_SETPOINT"].frames == v.counts["CACC_STATUS"].frames > 2000
    assert (v.radar, v.own, v.setpoint) == (last["RADAR_TARGET"], last["V2V_OUT"],
                                            last["ACC_SETPOINT"])
    assert v.time_gap() == pytest.approx(v.radar.spacing / v.own.speed)
    assert v.v2v_age(view.now) is not None and v.v2v_age(view.now) < 0.1


def test_bad_repeated_skipped_and_unknown_frames_are_counted_not_taken():
    view = PlatoonView(["vcan1"])
    fid, good = frame("RADAR_TARGET", TARGET, 1)
    view.on_frame("vcan1", 0.00, fid, good)
    corrupt = bytes([good[0] ^ 0x5A]) + good[1:]
    other = dataclasses.replace(TARGET, spacing=5.0)
    view.on_frame("vcan1", 0.01, fid, corrupt)
    view.on_frame("vcan1", 0.02, *frame("RADAR_TARGET", other, 1))  # the same counter
    view.on_frame("vcan1", 0.03, fid, good[:4])  # too short
    view.on_frame("vcan1", 0.04, *frame("RADAR_TARGET", TARGET, 4))  # 2 and 3 skipped
    view.on_frame("vcan2", 0.05, fid, good)  # no vehicle of this platoon
    view.on_frame("vcan1", 0.06, 0x7F1, bytes(8))  # no message of ours
    c = view.vehicles["vcan1"].counts["RADAR_TARGET"]
    assert (c.frames, c.bad, c.repeated, c.lost) == (5, {"crc": 1, "length": 1}, 1, 2)
    assert view.vehicles["vcan1"].radar == TARGET and view.unknown == 2


def test_a_mode_change_keeps_the_fault_bits_of_its_status():
    view = PlatoonView(["vcan1"])
    fid = CODEC.frame_id("CACC_STATUS")
    view.on_frame("vcan1", 1.0, fid, CODEC.encode("CACC_STATUS", STATUS, 0))
    stop = dataclasses.replace(STATUS, mode=int(Mode.SAFE_STOP), fault_radar=True,
                               takeover_request=True)
    view.on_frame("vcan1", 1.01, fid, CODEC.encode("CACC_STATUS", stop, 1))
    view.on_frame("vcan1", 1.02, fid, CODEC.encode("CACC_STATUS", stop, 2))  # no change
    assert [(c.old, c.new, c.causes) for c in view.changes] == [
        (None, Mode.CACC, ()), (Mode.CACC, Mode.SAFE_STOP, (Cause.RADAR, Cause.TAKEOVER))]
    v = view.vehicles["vcan1"]
    assert (v.mode, v.mode_since, v.causes) == (Mode.SAFE_STOP, 1.01,
                                                (Cause.RADAR, Cause.TAKEOVER))


def test_string_ratios_over_the_window():
    view = PlatoonView(["vcan1", "vcan2", "vcan3"], window=2.0)
    fid = CODEC.frame_id("V2V_OUT")
    for k in range(400):  # 4 s at 100 Hz: the first 2 s leave the window
        t = k / 100
        for n, amplitude in (("vcan1", 1.0 if t >= 2.0 else 5.0), ("vcan2", 0.8),
                             ("vcan3", 0.0)):
            own = V2vState(seq_nr=k % 256, speed=10.0, accel=amplitude * math.sin(3 * t),
                           input=0.0)
            view.on_frame(n, t, fid, CODEC.encode("V2V_OUT", own, k))
    r2, r3 = view.string_ratios()
    assert r2 == pytest.approx(0.8, rel=0.01) and r3 == 0.0
    assert PlatoonView(["vcan1", "vcan2"]).string_ratios() == [None]  # nothing yet


def test_a_setpoint_is_taken_as_the_drive_by_wire_reads_it():
    view = PlatoonView(["vcan1"])
    sp = AccelSetpoint(mode=int(Mode.CACC), engaged=True, takeover_request=False,
                       accel_cmd=-1.25)
    view.on_frame("vcan1", 0.0, *frame("ACC_SETPOINT", sp, 3))
    assert view.vehicles["vcan1"].setpoint == sp


def test_no_ratio_behind_a_steady_vehicle():
    """Cruising, the accelerations are sensor noise: their ratio says nothing."""
    view = PlatoonView(["vcan1", "vcan2"], window=1.0)
    fid = CODEC.frame_id("V2V_OUT")
    for k in range(100):
        for n, a in (("vcan1", 0.001 * (-1) ** k), ("vcan2", 0.003 * (-1) ** k)):
            own = V2vState(seq_nr=k, speed=9.0, accel=a, input=0.0)
            view.on_frame(n, k / 100, fid, CODEC.encode("V2V_OUT", own, k))
    assert view.string_ratios() == [None]
