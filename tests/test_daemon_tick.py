"""The daemon's tick through every transition, deterministically (injected clock)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from cacc.modes import INPUT_OF, Code, Mode

from .harness import code


def test_off_to_standby_to_cacc(h):
    assert h.step().mode is Mode.STANDBY  # first tick with valid inputs
    out = h.engage()
    assert out.mode is Mode.CACC and out.engaged and code(out) is Code.DRIVER_ENGAGE
    out = h.step(50)
    # 10 m/s reaches the bus as 33.335 rad/s * 0.3 m = 10.0005 m/s; times tau (alpha + b)
    assert out.mode is Mode.CACC and out.command == pytest.approx(0.0, abs=1e-3)


def test_no_inputs_stays_off_and_still_sends_disengaged_setpoints(h):
    out = h.step(5, sensors=False)
    assert out.mode is Mode.OFF and out.command == 0.0
    sp = h.sent("ACC_SETPOINT")
    assert len(sp) == 5 and not any(r.value.engaged for r in sp)
    # without its own speed the daemon tells the follower nothing rather than 0 m/s
    assert h.sent("V2V_OUT") == [] and len(h.sent("CACC_STATUS")) == 5
    h.step(2)
    assert [r.value.speed for r in h.sent("V2V_OUT")] == [h.script.speed] * 2


def test_engage_request_held_from_before_does_not_engage(h):
    h.script.engage = True
    h.step(5)
    assert h.outputs[-1].mode is Mode.STANDBY  # the level was there before STANDBY
    h.script.engage = False
    h.step()
    h.script.engage = True
    assert h.step().mode is Mode.CACC


def test_brake_goes_off_within_one_tick(h):
    h.engage()
    h.script.brake = True
    out = h.step()
    assert out.mode is Mode.OFF and code(out) is Code.BRAKE_PEDAL and out.command == 0.0


def test_v2v_loss_falls_back_to_acc_with_jerk_limited_change(h):
    h.script.spacing = 25.0  # 5 m more than desired: CACC wants to close it
    h.engage()
    h.step(100)
    ts, jerk = h.cfg.ts, h.cfg.limits.transition_jerk
    before = h.outputs[-1].command
    cmds = []
    for _ in range(int(h.cfg.timeouts.v2v) + 150):
        out = h.step(v2v=False)
        cmds.append(out.command)
    assert out.mode is Mode.ACC_FALLBACK
    steps = np.abs(np.diff([before, *cmds]))
    assert np.all(steps <= jerk * ts + 1e-12)
    assert any(o.reason is not None and INPUT_OF.get(o.reason.code) == "V2V"
               for o in h.outputs)


def test_return_to_cacc_needs_hysteresis(h):
    h.engage()
    h.step(20, v2v=False)
    assert h.outputs[-1].mode is Mode.ACC_FALLBACK
    need = h.cfg.return_delay_ticks
    h.step(need - 2)
    assert h.outputs[-1].mode is Mode.ACC_FALLBACK
    h.step(5)
    assert h.outputs[-1].mode is Mode.CACC


def test_implausible_v2v_falls_back(h):
    h.engage()
    h.script.pred_speed = 10.0
    h.step(5)
    # V2V says 14 m/s while the radar sees the predecessor at 10 m/s
    from cacc.contract import V2vState

    orig = h.script.cycle

    def lying(v2v=True, hmi=True):
        msgs = orig(v2v=False, hmi=hmi)
        msgs.append(h.script._frame("V2V_IN", V2vState(h.script.seq % 256, 14.0, 0.0, 0.0)))
        return msgs

    h.script.cycle = lying
    out = h.step()
    assert out.mode is Mode.ACC_FALLBACK and code(out) is Code.V2V_IMPLAUSIBLE
    assert out.faults.v2v_implausible


def test_sensor_loss_safe_stops_jerk_limited_with_takeover(h):
    h.engage()
    h.step(10)
    cmds = []
    for _ in range(200):
        out = h.step(sensors=False)
        cmds.append(out.command)
    assert out.mode is Mode.SAFE_STOP and out.takeover
    lim = h.cfg.limits
    assert cmds[-1] == pytest.approx(lim.safe_stop_decel)
    assert np.all(np.abs(np.diff(cmds)) <= lim.safe_stop_jerk * h.cfg.ts + 1e-12)
    # the loss is seen within the timeout plus one tick
    first = next(i for i, o in enumerate(h.outputs[-200:]) if o.mode is Mode.SAFE_STOP)
    assert first <= h.cfg.timeouts.radar + 1


def test_safe_stop_holds_until_driver_then_needs_new_engage(h):
    h.engage()
    h.step(20, sensors=False)
    assert h.outputs[-1].mode is Mode.SAFE_STOP
    h.step(20)  # sensors back: still SAFE_STOP
    assert h.outputs[-1].mode is Mode.SAFE_STOP
    h.script.disengage = True
    assert h.step().mode is Mode.OFF
    h.script.disengage = False
    assert h.step().mode is Mode.STANDBY
    assert h.step(10).mode is Mode.STANDBY
    assert h.engage().mode is Mode.CACC


def test_missed_slots_record_the_held_command(h):
    h.script.spacing = 22.0
    h.engage()
    h.step(5)
    held = h.svc.state.ctrl.command
    h.step(missed=3)
    window = h.svc.state.ctrl.ego.window()
    np.testing.assert_array_equal(window[1:4], [held, held, held])


def test_failed_setpoint_send_is_not_recorded_as_sent(h):
    h.script.spacing = 22.0
    h.engage()
    h.step(5)
    held = h.svc.state.ctrl.command

    def full(msg, timeout=None):
        import can

        raise can.CanOperationError("Transmit buffer full", error_code=105)

    real = h.bus.send
    h.bus.send = full
    h.step()
    assert h.svc.state.ctrl.command == held and h.svc.state.ctrl.ego.newest == held
    assert h.svc.send_failures >= 1
    h.bus.send = real
    h.step()
    assert h.svc.state.ctrl.command != held


def test_engaging_is_bumpless(h):
    h.script.accel = 0.8
    out = h.engage()
    assert abs(out.command - 0.8) <= h.cfg.limits.jerk_max * h.cfg.ts + 1e-9


def test_frames_carry_counters_crc_and_sequence(h):
    h.engage()
    h.step(30)
    sp, v2v, st = h.sent("ACC_SETPOINT"), h.sent("V2V_OUT"), h.sent("CACC_STATUS")
    assert len(sp) == len(v2v) == len(st) == len(h.outputs)
    assert [r.counter for r in sp] == [i % 15 for i in range(len(sp))]
    seqs = [r.value.seq_nr for r in v2v]
    assert all((b - a) % 256 == 1 for a, b in itertools.pairwise(seqs))
    assert [r.value.mode for r in st] == [int(o.mode) for o in h.outputs]
    assert all(math.isfinite(r.value.accel_cmd) for r in sp)
    engaged = [r for r in v2v][-10:]
    assert all(r.value.speed == pytest.approx(10.0, abs=0.01) for r in engaged)


def test_status_frame_reports_faults(h):
    h.engage()
    h.step(20, v2v=False)
    st = h.sent("CACC_STATUS")[-1].value
    assert st.mode == int(Mode.ACC_FALLBACK) and st.fault_v2v_stale and not st.fault_radar


def test_a_stall_longer_than_the_actuator_timeout_safe_stops(h):
    h.engage()
    h.step(10)
    out = h.step(missed=h.cfg.timeouts.actuator - 1)  # 40 ms: the actuator still holds
    assert out.mode is Mode.CACC
    out = h.step(missed=h.cfg.timeouts.actuator)  # 50 ms: it has fallen back by now
    assert out.mode is Mode.SAFE_STOP and out.takeover
    assert out.reason is not None and out.reason.code is Code.TICK_LOOP_STALLED
    assert "tick loop stalled 5 ticks" in out.reason.text


@pytest.mark.parametrize("measured", [3.7, -9.0])  # plausible IMU values beyond the limits
def test_engaging_at_a_measured_accel_beyond_the_limits_stays_in_them(h, measured):
    # found by bench/fuzz.py: the bumpless start used to carry the measurement through
    h.script.accel = measured
    out = h.engage()
    lim = h.cfg.limits
    assert lim.accel_min <= out.command <= lim.accel_max
    for _ in range(20):
        assert lim.accel_min <= h.step().command <= lim.accel_max
