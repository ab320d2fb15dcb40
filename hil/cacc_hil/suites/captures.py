"""The vcan stage's captures checked: every ``candump -L`` line decoded with its channel's
DBCs as ``cantools decode`` decodes it, ``cantools decode`` itself run on one line of every
frame id and on the newest setpoint, and the last setpoint each daemon left on the bus,
which must be its disengaged shutdown frame. Pure over the capture files: the VM's host
runs it on the files the guest wrote.

Each bus speaks what the follower's vehicle profile says (``channel_dbcs``): on the default
profile one channel, our contract's DBC and ACC_SETPOINT; on the sedan the powertrain's
DBC with the car's own request frame, the radar's DBC, our contract on the V2V gateway.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import cantools
from cantools.database.can import Database, Message

from cacc.contract import Codec, default_dbc_path
from cacc.modes import Mode
from cacc.scenario import Scenario
from cacc.vehicle_codec import VehicleCodec
from cacc_hil.run import follower_buses
from cacc_hil.suites.stage_record import CaptureCheck
from cacc_hil.world.wiring import Wiring

MIN_LINES = 1000  # per capture: every channel carries a 100 Hz frame, the runs last 20 s+


@dataclass(frozen=True)
class ChannelDbc:
    """What one bus's capture holds, as its follower's profile says: the DBC files of its
    channel (each with whether it loads strictly) and, on the channel that carries the
    setpoint, its frame ID and how to tell the shutdown frame."""

    files: tuple[tuple[Path, bool], ...]
    dbs: tuple[Database, ...]
    setpoint_id: int | None = None
    shutdown: Callable[[bytes], bool] | None = None  # payload -> is the disengaged last word

    def message(self, frame_id: int) -> tuple[int, Message]:
        """(index of the file, the message) of ``frame_id``; KeyError if no file has it."""
        for k, db in enumerate(self.dbs):
            try:
                return k, db.get_message_by_frame_id(frame_id)
            except KeyError:
                continue
        raise KeyError(frame_id)


def contract_channel(codec: Codec) -> ChannelDbc:
    """The default profile's one channel: our contract, ACC_SETPOINT."""
    sid = codec.frame_id("ACC_SETPOINT")

    def shutdown(data: bytes) -> bool:
        sp = codec.decode(sid, data).value
        return not sp.engaged and sp.mode == Mode.OFF

    return ChannelDbc(((default_dbc_path(), True),), (codec.db,), sid, shutdown)


def channel_dbcs(sc: Scenario, codec: Codec) -> dict[str, ChannelDbc]:
    """Each bus of ``sc``'s followers (vcanN, vcanN-LOGICAL) with its channel's DBCs."""
    out = {}
    for f, buses in zip(sc.followers, follower_buses(sc), strict=True):
        wiring = Wiring.of(f.config)
        sk, sid = wiring.setpoint_frame(codec)
        for k, (logical, bus) in enumerate(zip(wiring.channels, buses, strict=True)):
            spec = wiring.profile.channels[logical]
            files = [(p, spec.strict) for p in spec.files]
            dbs = list(spec.dbs)
            contract = default_dbc_path().resolve()
            if k in wiring.contract_on.values() and all(p.resolve() != contract
                                                        for p in spec.files):
                files.append((contract, True))  # our frames, which a profile need not list
                dbs.append(codec.db)
            here = k == sk
            out[bus] = ChannelDbc(tuple(files), tuple(dbs), sid if here else None,
                                  _shutdown_test(wiring, codec) if here else None)
    return out


def _shutdown_test(wiring: Wiring, codec: Codec) -> Callable[[bytes], bool]:
    vehicle = wiring.vehicle
    if vehicle is None or vehicle.setpoint is None:
        shutdown = contract_channel(codec).shutdown
        assert shutdown is not None
        return shutdown

    def own(data: bytes) -> bool:
        return request_state(vehicle, data)[1]
    return own


def request_state(vehicle: VehicleCodec, data: bytes) -> tuple[bool, bool]:
    """(engaged, shutdown) of the car's request frame: the shutdown frame has no engage or
    mode bit and no command."""
    command, bits, _counter = vehicle.decode_setpoint(data)
    engaged = bits.get("engaged", 0.0) >= 0.5
    return engaged, command == 0.0 and not engaged and bits.get("mode", 0.0) == 0


def setpoint_bus(sc: Scenario, codec: Codec) -> str:
    """The bus vehicle 1's setpoint goes out on, where the stage sends its corrupted one."""
    sk, _sid = Wiring.of(sc.followers[0].config).setpoint_frame(codec)
    return follower_buses(sc)[0][sk]


@dataclass
class CaptureScan:
    """One pass over a ``candump -L`` capture."""

    lines: int = 0
    undecoded: list[str] = field(default_factory=list)  # lines the DBC does not decode
    newest_setpoint: tuple[float, str] | None = None  # (timestamp, line) of the newest
    samples: dict[int, str] = field(default_factory=dict)  # frame id -> its first line
    file_of: dict[int, int] = field(default_factory=dict)  # frame id -> its DBC file's index


def scan_capture(capture: Path, channel: ChannelDbc) -> CaptureScan:
    """Every line decoded with the channel's DBCs as ``cantools decode`` decodes it (a frame
    id one holds, the exact length, every signal), and the newest setpoint by timestamp.

    Newest by timestamp, not by line: vcan stamps a frame when its sender hands it over, on
    the sender's CPU, and delivers it from that CPU's backlog; a daemon that moved to the
    other CPU between two frames can see them reach candump (and the HIL) swapped."""
    scan = CaptureScan()
    for text in capture.read_text(encoding="ascii", errors="replace").splitlines():
        if not text.strip():
            continue
        scan.lines += 1
        try:
            stamp, _channel, frame = text.split()
            fid_hex, data_hex = frame.split("#")
            fid, data = int(fid_hex, 16), bytes.fromhex(data_hex)
            k, message = channel.message(fid)
            if len(data) != message.length:
                raise ValueError(f"{len(data)} bytes")
            message.decode_simple(data, True, allow_truncated=False, allow_excess=False)
        except (ValueError, KeyError, cantools.database.DecodeError):
            scan.undecoded.append(text)
            continue
        scan.samples.setdefault(fid, text)
        scan.file_of[fid] = k
        t = float(stamp.strip("()"))
        if fid == channel.setpoint_id and (scan.newest_setpoint is None
                                           or t >= scan.newest_setpoint[0]):
            scan.newest_setpoint = (t, text)
    return scan


def cantools_decode(lines: list[str], dbc: Path, strict: bool = True) -> list[str]:
    """``cantools decode --single-line`` over ``lines``, as a user pipes candump into it."""
    loose = [] if strict else ["--no-strict"]
    out = subprocess.run(
        [sys.executable, "-m", "cantools", "decode", "--single-line", *loose, str(dbc)],
        input="".join(f"{x}\n" for x in lines), capture_output=True, text=True,
        check=True).stdout
    return [x for x in out.splitlines() if x.strip()]


def decode_captures(paths: dict[str, Path],
                    channels: dict[str, ChannelDbc]) -> dict[str, CaptureCheck]:
    """Each capture decoded line by line with its channel's DBCs, and, through the ``cantools
    decode`` command itself (once per DBC file), one line of every frame id it holds and its
    newest setpoint: the command takes a minute for a paper-5 run on an emulated machine, the
    same decoding in this process a few seconds. Counts per channel what did not decode."""
    scans = {n: scan_capture(p, channels[n]) for n, p in paths.items()}
    asked: dict[tuple[Path, bool], list[str]] = {}
    for n, s in scans.items():
        for fid, text in s.samples.items():
            asked.setdefault(channels[n].files[s.file_of[fid]], []).append(text)
        if s.newest_setpoint is not None:
            sid = channels[n].setpoint_id
            assert sid is not None
            asked.setdefault(channels[n].files[s.file_of[sid]], []).append(s.newest_setpoint[1])
    told = [x for (dbc, strict), lines in asked.items()
            for x in cantools_decode(lines, dbc, strict)]
    out = {}
    for n, s in scans.items():
        lines = [x for x in told if f") {n} " in x]
        undecoded, last = cantools_view(lines, channels[n])
        out[n] = CaptureCheck(
            lines=s.lines, undecoded=len(s.undecoded), undecoded_examples=s.undecoded[:3],
            frame_ids=len(s.samples), cantools_lines=len(lines),
            cantools_undecoded=len(undecoded), cantools_undecoded_examples=undecoded[:3],
            last_setpoint=last,
            last_setpoint_line=s.newest_setpoint[1] if s.newest_setpoint else None)
    return out


def is_shutdown(line: str, channel: ChannelDbc) -> bool:
    """Whether a candump -L line of the channel's setpoint is the disengaged last word."""
    assert channel.shutdown is not None
    return channel.shutdown(bytes.fromhex(line.split()[2].split("#")[1]))


def cantools_view(lines: list[str], channel: ChannelDbc) -> tuple[list[str], str | None]:
    """What ``cantools decode`` made of a channel's lines: the ones it could not decode (no
    message after " :: ", or not one of the channel's DBCs'), and its text of the newest
    setpoint."""
    names = {m.name for db in channel.dbs for m in db.messages}
    undecoded = [x for x in lines
                 if " :: " not in x or x.split(" :: ", 1)[1].split("(", 1)[0] not in names]
    if channel.setpoint_id is None:
        return undecoded, None
    sid = f" {channel.setpoint_id:03X}#"
    setpoints = [x for x in lines if sid in x and " :: " in x]
    # the newest by timestamp, "(1797334963.213343) vcan4 100#...": see scan_capture
    newest = max(setpoints, key=lambda x: float(x[1:x.index(")")]), default=None)
    return undecoded, None if newest is None else newest.split(" :: ", 1)[1]


def capture_checks(dumps: dict[str, Path], channels: dict[str, ChannelDbc], frame: str,
                   injected_on: str) -> tuple[dict[str, CaptureCheck], list[str]]:
    """The captures decoded (``decode_captures``) and what is wrong with them: lines the DBCs
    or ``cantools decode`` did not decode, a last setpoint that is not the shutdown frame,
    the corrupted setpoint missing from the capture of ``injected_on``."""
    problems = []
    captures = decode_captures(dumps, channels)
    for n, c in captures.items():
        if c.undecoded or c.lines < MIN_LINES:
            problems.append(f"{n}: the DBC decoded {c.lines - c.undecoded} of "
                            f"{c.lines} candump lines ({c.undecoded_examples})")
        if c.cantools_undecoded or c.cantools_lines < c.frame_ids:
            problems.append(f"{n}: `cantools decode` failed on {c.cantools_undecoded} of "
                            f"{c.cantools_lines} lines, one per frame id "
                            f"({c.cantools_undecoded_examples})")
        if channels[n].setpoint_id is None:
            continue
        line = c.last_setpoint_line
        if line is None or not is_shutdown(line, channels[n]):
            problems.append(f"{n}: last setpoint on the bus is not the shutdown frame: "
                            f"{line} (cantools: {c.last_setpoint})")
    if f" {injected_on} {frame}" not in dumps[injected_on].read_text():
        problems.append(f"the corrupted setpoint {frame} was not captured on {injected_on}")
    return captures, problems
