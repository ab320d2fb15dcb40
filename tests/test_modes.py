"""The mode transition function, table-driven."""

from __future__ import annotations

import dataclasses

import pytest

from caccd.modes import Conditions, Mode, transition

OK = Conditions(ego_problem=None, v2v_problem=None, hmi_ok=True, brake=False,
                gas_override=False, engage=False, disengage=False, internal_fault=None,
                v2v_good_ticks=1000, return_ticks=200)

M = Mode
CASES = [
    # (from, changes, to, reason contains)
    (M.OFF, {}, M.STANDBY, "inputs valid"),
    (M.OFF, {"ego_problem": "radar timeout"}, M.OFF, None),
    (M.OFF, {"hmi_ok": False}, M.OFF, None),
    (M.OFF, {"engage": True, "ego_problem": "x"}, M.OFF, None),
    (M.STANDBY, {}, M.STANDBY, None),
    (M.STANDBY, {"engage": True}, M.CACC, "driver engage"),
    (M.STANDBY, {"engage": True, "v2v_problem": "V2V lost"}, M.ACC_FALLBACK, "without V2V"),
    (M.STANDBY, {"ego_problem": "IMU timeout"}, M.OFF, "IMU timeout"),
    (M.STANDBY, {"hmi_ok": False}, M.OFF, "HMI lost"),
    (M.STANDBY, {"internal_fault": "boom"}, M.OFF, "boom"),
    (M.CACC, {}, M.CACC, None),
    (M.CACC, {"v2v_problem": "V2V timeout"}, M.ACC_FALLBACK, "V2V timeout"),
    (M.CACC, {"v2v_problem": "V2V implausible"}, M.ACC_FALLBACK, "implausible"),
    (M.CACC, {"ego_problem": "radar timeout"}, M.SAFE_STOP, "radar timeout"),
    (M.CACC, {"hmi_ok": False}, M.SAFE_STOP, "HMI lost"),
    (M.CACC, {"internal_fault": "listener errors"}, M.SAFE_STOP, "listener"),
    (M.CACC, {"brake": True}, M.OFF, "brake"),
    (M.CACC, {"disengage": True}, M.OFF, "disengage"),
    (M.CACC, {"gas_override": True}, M.OFF, "gas"),
    (M.ACC_FALLBACK, {"v2v_good_ticks": 199}, M.ACC_FALLBACK, None),
    (M.ACC_FALLBACK, {"v2v_good_ticks": 200}, M.CACC, "V2V good"),
    (M.ACC_FALLBACK, {"v2v_problem": "V2V lost"}, M.ACC_FALLBACK, None),
    (M.ACC_FALLBACK, {"ego_problem": "wheel speed timeout"}, M.SAFE_STOP, "wheel"),
    (M.ACC_FALLBACK, {"brake": True}, M.OFF, "brake"),
    (M.SAFE_STOP, {}, M.SAFE_STOP, None),  # never back to CACC by itself
    (M.SAFE_STOP, {"engage": True}, M.SAFE_STOP, None),
    (M.SAFE_STOP, {"brake": True}, M.OFF, "brake"),
    (M.SAFE_STOP, {"disengage": True}, M.OFF, "disengage"),
    (M.SAFE_STOP, {"gas_override": True}, M.OFF, "gas"),
    (M.OFF, {"brake": True}, M.OFF, None),
    (M.STANDBY, {"gas_override": True}, M.STANDBY, None),
]


@pytest.mark.parametrize("start,changes,end,reason", CASES)
def test_transition_table(start, changes, end, reason):
    mode, why = transition(start, dataclasses.replace(OK, **changes))
    assert mode is end
    if reason is None:
        assert why is None or mode is not start
    else:
        assert why is not None and reason in why


def test_every_mode_is_reached_and_left():
    reached = {end for _s, _c, end, _r in CASES}
    left = {start for start, _c, end, _r in CASES if end is not start}
    assert reached == set(Mode) and left == set(Mode)
