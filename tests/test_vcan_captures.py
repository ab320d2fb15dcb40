"""The VM stage's capture checks read the newest setpoint by its timestamp: vcan can hand a
sender's two frames to candump swapped when the sender moved between CPUs."""

from __future__ import annotations

from pathlib import Path

from cacc.contract import AccelSetpoint, Codec
from cacc_hil.vcan_stage import _decoded, last_setpoint

CODEC = Codec()
SID = CODEC.frame_id("ACC_SETPOINT")


def line(t: float, sp: AccelSetpoint, counter: int) -> str:
    return f"({t:.6f}) vcan4 {SID:03X}#{CODEC.encode('ACC_SETPOINT', sp, counter).hex().upper()}"


ENGAGED = AccelSetpoint(mode=2, engaged=True, takeover_request=False, accel_cmd=0.5)
SHUTDOWN = AccelSetpoint(mode=0, engaged=False, takeover_request=False, accel_cmd=0.0)


def test_the_newest_setpoint_by_timestamp_not_by_line(tmp_path: Path):
    log = tmp_path / "vcan4.log"
    log.write_text("\n".join([line(100.104, ENGAGED, 9), line(100.213, SHUTDOWN, 11),
                              line(100.180, ENGAGED, 10)]) + "\n")
    last = last_setpoint(log, CODEC)
    assert last is not None and not last.engaged and last.mode == 0


def test_the_reported_cantools_line_is_the_same_frame():
    lines = [line(100.104, ENGAGED, 9) + " :: ACC_SETPOINT(Engaged: 1)",
             line(100.213, SHUTDOWN, 11) + " :: ACC_SETPOINT(Engaged: 0)",
             line(100.180, ENGAGED, 10) + " :: ACC_SETPOINT(Engaged: 1)"]
    assert _decoded("vcan4", lines, CODEC)["last_setpoint"] == "ACC_SETPOINT(Engaged: 0)"
