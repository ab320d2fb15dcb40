"""A VM stage leaves its capture checks to the host (``--defer-captures``):
``finish_captures`` runs them on the files the guest wrote, adds what it finds to each
scenario's problems and to the stage's exit code, and leaves checked scenarios alone."""

from __future__ import annotations

from pathlib import Path

import pytest

from cacc import records
from cacc.contract import AccelSetpoint, Codec
from cacc_hil.suites.stage_record import CaptureCheck, Stage
from cacc_hil.suites.vcan_stage import corrupted_setpoint, finish_captures

from .reporttools import scenario_result, stage

CODEC = Codec()
SID = CODEC.frame_id("ACC_SETPOINT")
CORRUPTED = corrupted_setpoint(CODEC)
ENGAGED = AccelSetpoint(mode=2, engaged=True, takeover_request=False, accel_cmd=0.5)
SHUTDOWN = AccelSetpoint(mode=0, engaged=False, takeover_request=False, accel_cmd=0.0)
LINES = 1200  # the stage wants more than 1000 lines per channel


def capture(last: AccelSetpoint, with_corrupted: bool) -> str:
    lines = [f"({100 + k / 100:.6f}) vcan1 {SID:03X}#"
             f"{CODEC.encode('ACC_SETPOINT', ENGAGED, k).hex().upper()}" for k in range(LINES)]
    if with_corrupted:
        lines.insert(LINES // 2, f"(105.005000) vcan1 {CORRUPTED}")
    lines.append(f"(120.000000) vcan1 {SID:03X}#"
                 f"{CODEC.encode('ACC_SETPOINT', last, LINES).hex().upper()}")
    return "\n".join(lines) + "\n"


def write_stage(out: Path, last: AccelSetpoint, with_corrupted: bool,
                checked: dict[str, CaptureCheck] | None = None) -> None:
    logs = out / "paper-5" / "run0" / "logs"
    logs.mkdir(parents=True)
    (logs / "vcan1.log").write_text(capture(last, with_corrupted))
    scenario = scenario_result(time_scale=12.0, corrupted_frame=CORRUPTED, captures=checked,
                               capture_logs={"vcan1": "paper-5/run0/logs/vcan1.log"})
    records.write(stage({"paper-5": scenario}), out / "stage.json")


CASES = [
    # last setpoint, corrupted frame captured, exit code, problem expected (substring)
    ("clean", SHUTDOWN, True, 0, None),
    ("still engaged at the end", ENGAGED, True, 1, "not the shutdown frame"),
    ("corrupted frame not captured", SHUTDOWN, False, 1, "was not captured on vcan1"),
]


@pytest.mark.parametrize(("last", "with_corrupted", "code", "problem"),
                         [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_the_host_checks_what_the_guest_left(tmp_path: Path, last: AccelSetpoint,
                                            with_corrupted: bool, code: int,
                                            problem: str | None):
    write_stage(tmp_path, last, with_corrupted)
    got, summary = finish_captures(tmp_path)
    r = records.read(Stage, tmp_path / "stage.json").scenarios["paper-5"]
    assert got == code and r.captures is not None
    c = r.captures["vcan1"]
    assert (c.lines, c.undecoded) == (LINES + 1 + with_corrupted, 0)
    assert r.decode_seconds is not None
    if problem is None:
        assert r.problems == [] and "paper-5: ok" in summary
    else:
        assert any(problem in p for p in r.problems), r.problems
        assert "paper-5: FAILED" in summary


def test_a_scenario_checked_in_the_stage_is_left_alone(tmp_path: Path):
    # an engaged last setpoint would be a problem if it were checked again
    checked = {"vcan1": CaptureCheck(7, 0, [], 1, 1, 0, [], None, None)}
    write_stage(tmp_path, ENGAGED, True, checked=checked)
    assert finish_captures(tmp_path)[0] == 0
    r = records.read(Stage, tmp_path / "stage.json").scenarios["paper-5"]
    assert r.captures == checked and r.problems == []
