"""The mode transition function, table-driven."""

from __future__ import annotations

import dataclasses

import pytest

from cacc.modes import Code, Mode, Reason
from caccd.transitions import Conditions, transition

OK = Conditions(ego_problem=None, v2v_problem=None, hmi_ok=True, brake=False,
                gas_override=False, engage=False, disengage=False, internal_fault=None,
                v2v_good_ticks=1000, return_ticks=200)

M, C = Mode, Code
RADAR = Reason(C.RADAR_TIMEOUT, "radar timeout (62 ms)")
IMU = Reason(C.IMU_TIMEOUT, "IMU timeout (61 ms)")
WHEEL = Reason(C.WHEEL_SPEED_TIMEOUT, "wheel speed timeout (60 ms)")
V2V_LOST = Reason(C.V2V_LOST, "V2V lost")
V2V_TIMEOUT = Reason(C.V2V_TIMEOUT, "V2V timeout (110 ms)")
IMPLAUSIBLE = Reason(C.V2V_IMPLAUSIBLE, "V2V implausible (V2V 9.00 m/s, radar 11.00 m/s)")
LISTENER = Reason(C.LISTENER_ERRORS, "listener errors: 1")
CUT_IN = Reason(C.TARGET_CUT_IN, "cut-in: target 1 -> 7 at 14.0 m (was 30.0 m)")
CUT_OUT = Reason(C.TARGET_CUT_OUT, "cut-out: target 1 -> 7 at 45.0 m (was 30.0 m)")
TOO_CLOSE = Reason(C.TARGET_TOO_CLOSE, "target too close: 6.0 m closing at 8.0 m/s")
CASES = [
    # (from, changes, to, the code of why it changed: the problem's own, where it passes one)
    (M.OFF, {}, M.STANDBY, C.INPUTS_VALID),
    (M.OFF, {"ego_problem": RADAR}, M.OFF, None),
    (M.OFF, {"hmi_ok": False}, M.OFF, None),
    (M.OFF, {"engage": True, "ego_problem": RADAR}, M.OFF, None),
    (M.STANDBY, {}, M.STANDBY, None),
    (M.STANDBY, {"engage": True}, M.CACC, C.DRIVER_ENGAGE),
    (M.STANDBY, {"engage": True, "v2v_problem": V2V_LOST}, M.ACC_FALLBACK,
     C.ENGAGE_WITHOUT_V2V),
    (M.STANDBY, {"ego_problem": IMU}, M.OFF, C.IMU_TIMEOUT),
    (M.STANDBY, {"hmi_ok": False}, M.OFF, C.HMI_LOST),
    (M.STANDBY, {"internal_fault": LISTENER}, M.OFF, C.LISTENER_ERRORS),
    (M.CACC, {}, M.CACC, None),
    (M.CACC, {"v2v_problem": V2V_TIMEOUT}, M.ACC_FALLBACK, C.V2V_TIMEOUT),
    (M.CACC, {"v2v_problem": IMPLAUSIBLE}, M.ACC_FALLBACK, C.V2V_IMPLAUSIBLE),
    (M.CACC, {"ego_problem": RADAR}, M.SAFE_STOP, C.RADAR_TIMEOUT),
    (M.CACC, {"hmi_ok": False}, M.SAFE_STOP, C.HMI_LOST),
    (M.CACC, {"internal_fault": LISTENER}, M.SAFE_STOP, C.LISTENER_ERRORS),
    (M.CACC, {"brake": True}, M.OFF, C.BRAKE_PEDAL),
    (M.CACC, {"disengage": True}, M.OFF, C.DRIVER_DISENGAGE),
    (M.CACC, {"gas_override": True}, M.OFF, C.GAS_OVERRIDE),
    (M.ACC_FALLBACK, {"v2v_good_ticks": 199}, M.ACC_FALLBACK, None),
    (M.ACC_FALLBACK, {"v2v_good_ticks": 200}, M.CACC, C.V2V_RESTORED),
    (M.ACC_FALLBACK, {"v2v_problem": V2V_LOST}, M.ACC_FALLBACK, None),
    (M.ACC_FALLBACK, {"ego_problem": WHEEL}, M.SAFE_STOP, C.WHEEL_SPEED_TIMEOUT),
    (M.ACC_FALLBACK, {"brake": True}, M.OFF, C.BRAKE_PEDAL),
    (M.SAFE_STOP, {}, M.SAFE_STOP, None),  # never back to CACC by itself
    (M.SAFE_STOP, {"engage": True}, M.SAFE_STOP, None),
    (M.SAFE_STOP, {"brake": True}, M.OFF, C.BRAKE_PEDAL),
    (M.SAFE_STOP, {"disengage": True}, M.OFF, C.DRIVER_DISENGAGE),
    (M.SAFE_STOP, {"gas_override": True}, M.OFF, C.GAS_OVERRIDE),
    (M.OFF, {"brake": True}, M.OFF, None),
    (M.STANDBY, {"gas_override": True}, M.STANDBY, None),
    # the vehicle ahead: another target is traffic, not a fault
    (M.CACC, {"target_change": CUT_IN}, M.ACC_FALLBACK, C.TARGET_CUT_IN),
    (M.CACC, {"target_change": CUT_OUT}, M.ACC_FALLBACK, C.TARGET_CUT_OUT),
    (M.CACC, {"target_change": CUT_IN, "v2v_problem": IMPLAUSIBLE}, M.ACC_FALLBACK,
     C.TARGET_CUT_IN),
    (M.ACC_FALLBACK, {"target_change": CUT_IN}, M.ACC_FALLBACK, None),
    (M.STANDBY, {"target_change": CUT_IN}, M.STANDBY, None),
    (M.ACC_FALLBACK, {"opening": True}, M.ACC_FALLBACK, None),  # the gap first
    (M.CACC, {"too_close": TOO_CLOSE}, M.SAFE_STOP, C.TARGET_TOO_CLOSE),
    (M.ACC_FALLBACK, {"too_close": TOO_CLOSE, "target_change": CUT_IN}, M.SAFE_STOP,
     C.TARGET_TOO_CLOSE),
    (M.CACC, {"too_close": TOO_CLOSE, "ego_problem": RADAR}, M.SAFE_STOP, C.RADAR_TIMEOUT),
    (M.CACC, {"too_close": TOO_CLOSE, "brake": True}, M.OFF, C.BRAKE_PEDAL),
]


@pytest.mark.parametrize("start,changes,end,reason", CASES)
def test_transition_table(start, changes, end, reason):
    mode, why = transition(start, dataclasses.replace(OK, **changes))
    assert mode is end
    if reason is None:
        assert why is None
    else:
        assert why is not None and why.code is reason and why.text


def test_a_problem_is_passed_on_with_its_sentence():
    _, why = transition(Mode.CACC, dataclasses.replace(OK, ego_problem=RADAR))
    assert why == RADAR


def test_every_mode_is_reached_and_left():
    reached = {end for _s, _c, end, _r in CASES}
    left = {start for start, _c, end, _r in CASES if end is not start}
    assert reached == set(Mode) and left == set(Mode)
