"""The VM stage's capture checks read the newest setpoint by its timestamp: vcan can hand a
sender's two frames to candump swapped when the sender moved between CPUs."""

from __future__ import annotations

from pathlib import Path

from cacc.contract import AccelSetpoint, Codec
from cacc_hil.suites.captures import (
    cantools_view,
    contract_channel,
    decode_captures,
    is_shutdown,
    scan_capture,
)

CODEC = Codec()
SID = CODEC.frame_id("ACC_SETPOINT")
CHANNEL = contract_channel(CODEC)


def line(t: float, sp: AccelSetpoint, counter: int) -> str:
    return f"({t:.6f}) vcan4 {SID:03X}#{CODEC.encode('ACC_SETPOINT', sp, counter).hex().upper()}"


ENGAGED = AccelSetpoint(mode=2, engaged=True, takeover_request=False, accel_cmd=0.5)
SHUTDOWN = AccelSetpoint(mode=0, engaged=False, takeover_request=False, accel_cmd=0.0)


def test_the_newest_setpoint_by_timestamp_not_by_line(tmp_path: Path):
    log = tmp_path / "vcan4.log"
    log.write_text("\n".join([line(100.104, ENGAGED, 9), line(100.213, SHUTDOWN, 11),
                              line(100.180, ENGAGED, 10)]) + "\n")
    newest = scan_capture(log, CHANNEL).newest_setpoint
    assert newest is not None
    assert is_shutdown(newest[1], CHANNEL)


def test_the_reported_cantools_line_is_the_same_frame():
    lines = [line(100.104, ENGAGED, 9) + " :: ACC_SETPOINT(Engaged: 1)",
             line(100.213, SHUTDOWN, 11) + " :: ACC_SETPOINT(Engaged: 0)",
             line(100.180, ENGAGED, 10) + " :: ACC_SETPOINT(Engaged: 1)"]
    assert cantools_view(lines, CHANNEL)[1] == "ACC_SETPOINT(Engaged: 0)"


def test_a_capture_line_the_dbc_cannot_decode_is_counted(tmp_path: Path):
    good = line(100.0, ENGAGED, 1)
    unknown = "(100.010000) vcan4 7F1#0000000000000000"  # not in the DBC
    short = f"(100.020000) vcan4 {SID:03X}#AF04"  # 2 of ACC_SETPOINT's 8 bytes
    garbled = "(100.030000) vcan4 10#ZZ"
    log = tmp_path / "vcan4.log"
    log.write_text("\n".join([good, unknown, short, garbled, line(100.04, SHUTDOWN, 2)]) + "\n")
    scan = scan_capture(log, CHANNEL)
    assert scan.lines == 5
    assert scan.undecoded == [unknown, short, garbled]
    assert scan.samples == {SID: good}
    assert scan.newest_setpoint is not None and scan.newest_setpoint[0] == 100.04


def test_decode_captures_runs_cantools_decode_on_one_line_per_frame_id(tmp_path: Path):
    log = tmp_path / "vcan4.log"
    log.write_text("\n".join(line(100.0 + k / 100, ENGAGED, k) for k in range(12))
                   + "\n" + line(100.5, SHUTDOWN, 12) + "\n")
    got = decode_captures({"vcan4": log}, {"vcan4": CHANNEL})["vcan4"]
    assert (got.lines, got.undecoded, got.frame_ids) == (13, 0, 1)
    # the first line of the id, and the newest setpoint
    assert (got.cantools_lines, got.cantools_undecoded) == (2, 0)
    assert got.last_setpoint is not None
    assert got.last_setpoint.startswith("ACC_SETPOINT(") and "Engaged: 0" in got.last_setpoint


def test_cantools_unknown_frame_ids_are_not_decoded():
    lines = ["(100.000000) vcan4 7F1#00 :: Unknown frame id 2033 (0x7f1)",
             line(100.1, SHUTDOWN, 1) + " :: ACC_SETPOINT(Engaged: 0)"]
    undecoded, _last = cantools_view(lines, CHANNEL)
    assert undecoded == lines[:1]
