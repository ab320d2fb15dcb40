"""The vcan stage's captures checked: every ``candump -L`` line decoded with the DBC as
``cantools decode`` decodes it, ``cantools decode`` itself run on one line of every frame id
and on the newest setpoint, and the last setpoint each daemon left on the bus, which must
be its disengaged shutdown frame. Pure over the capture files: the VM's host runs it on the
files the guest wrote."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import cantools

from cacc.contract import AccelSetpoint, Codec, default_dbc_path
from cacc.modes import Mode
from cacc_hil.suites.stage_record import CaptureCheck


@dataclass
class CaptureScan:
    """One pass over a ``candump -L`` capture."""

    lines: int = 0
    undecoded: list[str] = field(default_factory=list)  # lines the DBC does not decode
    newest_setpoint: tuple[float, str] | None = None  # (timestamp, line) of the newest
    samples: dict[int, str] = field(default_factory=dict)  # frame id -> its first line


def scan_capture(capture: Path, codec: Codec) -> CaptureScan:
    """Every line decoded with the DBC as ``cantools decode`` decodes it (a frame id it
    holds, the exact length, every signal), and the newest ACC_SETPOINT by timestamp.

    Newest by timestamp, not by line: vcan stamps a frame when its sender hands it over, on
    the sender's CPU, and delivers it from that CPU's backlog; a daemon that moved to the
    other CPU between two frames can see them reach candump (and the HIL) swapped."""
    sid = codec.frame_id("ACC_SETPOINT")
    scan = CaptureScan()
    for text in capture.read_text(encoding="ascii", errors="replace").splitlines():
        if not text.strip():
            continue
        scan.lines += 1
        try:
            stamp, _channel, frame = text.split()
            fid_hex, data_hex = frame.split("#")
            fid, data = int(fid_hex, 16), bytes.fromhex(data_hex)
            message = codec.db.get_message_by_frame_id(fid)
            if len(data) != message.length:
                raise ValueError(f"{len(data)} bytes")
            message.decode_simple(data, True, allow_truncated=False, allow_excess=False)
        except (ValueError, KeyError, cantools.database.DecodeError):
            scan.undecoded.append(text)
            continue
        scan.samples.setdefault(fid, text)
        t = float(stamp.strip("()"))
        if fid == sid and (scan.newest_setpoint is None or t >= scan.newest_setpoint[0]):
            scan.newest_setpoint = (t, text)
    return scan


def cantools_decode(lines: list[str]) -> list[str]:
    """``cantools decode --single-line`` over ``lines``, as a user pipes candump into it."""
    out = subprocess.run(
        [sys.executable, "-m", "cantools", "decode", "--single-line", str(default_dbc_path())],
        input="".join(f"{x}\n" for x in lines), capture_output=True, text=True,
        check=True).stdout
    return [x for x in out.splitlines() if x.strip()]


def decode_captures(paths: dict[str, Path], codec: Codec) -> dict[str, CaptureCheck]:
    """Each capture decoded line by line with the DBC, and, through the ``cantools decode``
    command itself, one line of every frame id it holds and its newest setpoint: the
    command takes a minute for a paper-5 run on an emulated machine, the same decoding in
    this process a few seconds. Counts per channel what did not decode."""
    scans = {n: scan_capture(p, codec) for n, p in paths.items()}
    asked = {n: list(s.samples.values()) + ([s.newest_setpoint[1]] if s.newest_setpoint else [])
             for n, s in scans.items()}
    told = cantools_decode([x for lines in asked.values() for x in lines])
    out = {}
    for n, s in scans.items():
        lines = [x for x in told if f") {n} " in x]
        undecoded, last = cantools_view(lines, codec)
        out[n] = CaptureCheck(
            lines=s.lines, undecoded=len(s.undecoded), undecoded_examples=s.undecoded[:3],
            frame_ids=len(s.samples), cantools_lines=len(lines),
            cantools_undecoded=len(undecoded), cantools_undecoded_examples=undecoded[:3],
            last_setpoint=last,
            last_setpoint_line=s.newest_setpoint[1] if s.newest_setpoint else None)
    return out


def setpoint_of(line: str, codec: Codec) -> AccelSetpoint:
    """The setpoint a candump -L line of ACC_SETPOINT carries, as the drive-by-wire reads it."""
    frame = line.split()[2]
    value = codec.decode(codec.frame_id("ACC_SETPOINT"), bytes.fromhex(frame.split("#")[1])).value
    assert isinstance(value, AccelSetpoint)
    return value


def cantools_view(lines: list[str], codec: Codec) -> tuple[list[str], str | None]:
    """What ``cantools decode`` made of a channel's lines: the ones it could not decode (no
    message after " :: ", or not one of the DBC's), and its text of the newest setpoint."""
    names = {m.name for m in codec.db.messages}
    undecoded = [x for x in lines
                 if " :: " not in x or x.split(" :: ", 1)[1].split("(", 1)[0] not in names]
    sid = f" {codec.frame_id('ACC_SETPOINT'):03X}#"
    setpoints = [x for x in lines if sid in x and " :: " in x]
    # the newest by timestamp, "(1797334963.213343) vcan4 100#...": see scan_capture
    newest = max(setpoints, key=lambda x: float(x[1:x.index(")")]), default=None)
    return undecoded, None if newest is None else newest.split(" :: ", 1)[1]


def capture_checks(dumps: dict[str, Path], codec: Codec,
                   frame: str) -> tuple[dict[str, CaptureCheck], list[str]]:
    """The captures decoded (``decode_captures``) and what is wrong with them: lines the DBC
    or ``cantools decode`` did not decode, a last setpoint that is not the shutdown frame,
    the corrupted setpoint missing from vcan1's capture."""
    problems = []
    captures = decode_captures(dumps, codec)
    for n, c in captures.items():
        if c.undecoded or c.lines < 1000:
            problems.append(f"{n}: the DBC decoded {c.lines - c.undecoded} of "
                            f"{c.lines} candump lines ({c.undecoded_examples})")
        if c.cantools_undecoded or c.cantools_lines < c.frame_ids:
            problems.append(f"{n}: `cantools decode` failed on {c.cantools_undecoded} of "
                            f"{c.cantools_lines} lines, one per frame id "
                            f"({c.cantools_undecoded_examples})")
        line = c.last_setpoint_line
        last = None if line is None else setpoint_of(line, codec)
        if last is None or last.engaged or last.mode != Mode.OFF:
            problems.append(f"{n}: last setpoint on the bus is not the shutdown frame: "
                            f"{last} (cantools: {c.last_setpoint})")
    if f" vcan1 {frame}" not in dumps["vcan1"].read_text():
        problems.append(f"the corrupted setpoint {frame} was not captured on vcan1")
    return captures, problems
