"""The deployment checks, run inside the systemd guest of ``cacc_hil.suites.deploy_stage``
once the README's install script has run: the units under a real systemd.

    /opt/predictor-cacc/bin/python -m cacc_hil.suites.deploy_checks --out DIR --capture FILE

It runs from the installed wheel, as everything else in the guest does. Each check reads
``systemctl``, ``journalctl``, ``systemd-analyze`` and a ``candump -L`` capture of ``can0``,
and writes its verdict with what it saw to ``DIR/deploy.json``:

* ``ready``: ``caccd@vehicle1`` is ``active (running)``, and became active only after its
  first setpoint was on the bus (READY), which came after its process started;
* ``status``: while the HIL drives it (``cacc hil``), the unit's ``Status:`` text follows the
  daemon's mode lines in the journal;
* ``events``: the journal holds the daemon's ``key=value`` event lines, mode changes with
  their codes among them;
* ``watchdog``: after SIGSTOP systemd's watchdog kills the daemon and ``Restart=on-failure``
  starts a new one; meanwhile the setpoints stop on the bus (candump) and the HIL's
  drive-by-wire falls back;
* ``stop``: ``systemctl stop`` ends it within ``TimeoutStopSec`` with a clean exit, and the
  last setpoint on the bus is the disengaged one;
* ``ordering``: ``can-up@can0`` had finished before ``caccd@vehicle1`` started (journal
  timestamps);
* ``logger``: ``cacc-can-logger@can0`` wrote a log, and ``cacc replay`` replays it;
* ``security``: ``systemd-analyze security caccd@vehicle1``'s exposure score, at most
  ``EXPOSURE_MAX``.

With ``--several-buses``, a second vehicle too: ``caccd@sedan``, the sedan profile's car on
three interfaces (``can0``-``can2``), installed by the second block of docs/deployment.md:

* ``sedan ready``, ``sedan ordering`` (every ``can-up@`` of its drop-in finished before it
  started) and ``sedan stop`` (its last request frame on the bus is the car's shutdown
  frame), as for vehicle 1.

The judging functions are pure (text or records in, a verdict out), so the host's tests
check them without a guest.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import itertools
import json
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import can

from cacc.contract import Codec
from cacc_hil.suites.captures import contract_channel, request_state

UNIT = "caccd@vehicle1.service"
LOGGER = "cacc-can-logger@can0.service"
CHANNEL = "can0"
PREFIX = Path("/opt/predictor-cacc/bin")
CONFIG = Path("/etc/cacc/vehicle1.yaml")
SEDAN_CONFIG = Path("/etc/cacc/sedan.yaml")  # docs/deployment.md's vehicle on three buses
EXPOSURE_MAX = 1.8  # systemd-analyze security's score for the unit, docs/deployment.md
TIMEOUT_STOP = 3.0  # s, caccd@.service's TimeoutStopSec
WATCHDOG = 1.0  # s, caccd@.service's WatchdogSec
HIL_SCENARIO = "experiment-2"  # one follower, vehicle 1, engaged from the start
# wall seconds per scenario second for the daemon (the stage's drop-in) and the HIL: TCG
# runs Python about ten times slower than the host, and at 1x the HIL's late slots kept the
# daemon's inputs stale, so it never left OFF. The VM stage runs experiment-2 at 6x or more
TIME_SCALE = 8.0
POLL = 0.1  # s between two reads of the unit's Status: text
STATUS_SECONDS = 20.0  # s of the HIL run read before the watchdog check
INSTALL_TIMEOUT = 900.0  # s for the second install block under TCG (~1 min)
RESTART_WAIT = 60.0  # s for the watchdog kill and the restart: ~20 s of imports under TCG
# journald's catalogue: a unit's start job begins; a unit's job ended (JOB_RESULT=done)
MSG_STARTING = "7d4958e842da4a758f6c1cdc7b36dcc5"
MSG_JOB_DONE = "39f53479d3a045ac8e11786248231fbf"


@dataclass(frozen=True)
class Check:
    name: str
    ok: bool
    detail: str


@dataclass(frozen=True)
class Setpoint:
    """One setpoint of the capture, decoded through the vehicle's DBC."""

    wall: float  # s, candump -L's timestamp (wall clock)
    engaged: bool
    shutdown: bool  # the disengaged last word: not engaged, mode OFF, no command


@dataclass(frozen=True)
class SetpointReader:
    """Where a vehicle's setpoint goes out and how its payload reads: the contract's
    ACC_SETPOINT, or the car's own request frame through its profile."""

    channel: str  # the interface, as candump names it
    frame_id: int
    read: Callable[[bytes], tuple[bool, bool]]  # payload -> (engaged, shutdown)


@dataclass(frozen=True)
class Target:
    """One daemon instance under test: its unit, the can-up@ units its drop-in requires, and
    its setpoints on the capture."""

    unit: str
    can_ups: tuple[str, ...]
    setpoint: SetpointReader


# -- pure judges -------------------------------------------------------------------------


def contract_reader(codec: Codec, channel: str = CHANNEL) -> SetpointReader:
    """ACC_SETPOINT of dbc/cacc.dbc on ``channel``: the default profile's setpoint."""
    contract = contract_channel(codec)
    sid, shutdown = contract.setpoint_id, contract.shutdown
    assert sid is not None and shutdown is not None

    def read(data: bytes) -> tuple[bool, bool]:
        return codec.decode(sid, data).value.engaged, shutdown(data)

    return SetpointReader(channel, sid, read)


def setpoints(frames: Sequence[can.Message], reader: SetpointReader) -> list[Setpoint]:
    """The setpoints among a capture's frames (``can.LogReader``'s)."""
    out = []
    for m in frames:
        if m.arbitration_id == reader.frame_id and m.channel == reader.channel:
            engaged, shutdown = reader.read(bytes(m.data))
            out.append(Setpoint(m.timestamp, engaged, shutdown))
    return out


def exposure(text: str) -> float | None:
    """The score of ``systemd-analyze security UNIT``'s last line, or None."""
    m = re.search(r"Overall exposure level for \S+: (\d+(?:\.\d+)?)", text)
    return float(m.group(1)) if m else None


def status_mode(text: str) -> str | None:
    """``mode=CACC (reason)`` -> ``CACC``."""
    m = re.match(r"mode=(\w+)", text)
    return m.group(1) if m else None


def status_follows(polled: Sequence[str], journal: Sequence[str]) -> tuple[bool, str]:
    """Each mode read from ``Status:``, in order, is a mode the journal's lines went through
    in that order (a poll may miss a short one); at least two were read."""
    distinct = [m for i, m in enumerate(polled) if i == 0 or polled[i - 1] != m]
    it = iter(journal)
    in_order = all(any(m == j for j in it) for m in distinct)
    ok = in_order and len(distinct) >= 2
    return ok, f"Status: {' -> '.join(distinct)}; journal: {' -> '.join(journal)}"


def journal_modes(lines: Sequence[dict[str, str]]) -> list[str]:
    """The modes a daemon went through, from its journal lines: READY's, then each change."""
    modes = []
    for f in lines:
        if f.get("event") in ("ready", "mode") and "mode" in f:
            modes.append(f["mode"])
    return modes


def setpoint_gap(sp: Sequence[Setpoint], after: float) -> tuple[float, Setpoint | None]:
    """The longest pause in the setpoints from ``after`` on, and the first setpoint after
    that pause."""
    best, first = 0.0, None
    for a, b in itertools.pairwise(s for s in sp if s.wall >= after):
        if b.wall - a.wall > best:
            best, first = b.wall - a.wall, b
    return best, first


def first_after(entries: Sequence[dict[str, str]], unit: str, message_id: str) -> float | None:
    """The monotonic time (s) of a unit's first journal entry with that catalogue id."""
    for e in entries:
        if e.get("UNIT") == unit and e.get("MESSAGE_ID") == message_id:
            return int(e["__MONOTONIC_TIMESTAMP"]) / 1e6
    return None


def ordering(entries: Sequence[dict[str, str]], unit: str, can_ups: Sequence[str],
             name: str = "ordering") -> Check:
    """Every ``can_ups`` unit's job had finished before ``unit`` began starting."""
    ups = {u: first_after(entries, u, MSG_JOB_DONE) for u in can_ups}
    start = first_after(entries, unit, MSG_STARTING)
    ok = bool(ups) and start is not None and all(t is not None and t <= start
                                                 for t in ups.values())
    return Check(name, ok, ", ".join(f"{u} finished at {t} s" for u, t in ups.items())
                 + f", {unit} starting at {start} s (CLOCK_MONOTONIC, from the journal)")


# -- the guest's tools -------------------------------------------------------------------


def sh(*cmd: str, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(list(cmd), capture_output=True, text=True, timeout=timeout)


def show(unit: str, *props: str) -> dict[str, str]:
    done = sh("systemctl", "show", unit, *(f"--property={p}" for p in props))
    return dict(line.split("=", 1) for line in done.stdout.splitlines() if "=" in line)


def read_log(path: Path) -> list[can.Message]:
    """A ``candump -L`` file's frames, each with its timestamp and channel."""
    with can.LogReader(str(path)) as reader:
        return list(reader)


@functools.cache
def codec() -> Codec:
    return Codec()


def vehicle1() -> Target:
    return Target(UNIT, ("can-up@can0.service",), contract_reader(codec()))


def profile_target(config: Path) -> Target:
    """The instance of ``config`` (``caccd@NAME``, NAME its stem) on a vehicle profile: its
    interfaces from the config, its request frame from the profile's DBC."""
    from cacc.config import load_config
    from cacc.profile_load import vehicle_profile
    from cacc.vehicle_codec import VehicleCodec

    cfg = load_config(config)
    profile, bound = vehicle_profile(cfg)
    vehicle = VehicleCodec(profile, cfg.wheel_radius)
    sp = vehicle.setpoint
    assert sp is not None, f"{config}: its profile maps no request frame"

    def read(data: bytes) -> tuple[bool, bool]:
        return request_state(vehicle, data)
    channel = bound[sp.accel.channel].channel
    assert channel is not None
    request = vehicle.codecs[(sp.accel.channel, sp.accel.message.name)]
    return Target(f"caccd@{config.stem}.service",
                  tuple(f"can-up@{b.channel}.service" for b in bound.values()),
                  SetpointReader(channel, request.frame_id, read))


def capture_setpoints(capture: Path, target: Target) -> list[Setpoint]:
    return setpoints(read_log(capture), target.setpoint)


def daemon_lines() -> list[dict[str, str]]:
    from caccd.logs import parse

    done = sh("journalctl", "--unit", UNIT, "--output", "cat", "--no-pager")
    return [parse(line) for line in done.stdout.splitlines() if "event=" in line]


def journal_entries() -> list[dict[str, str]]:
    done = sh("journalctl", "--output", "json", "--no-pager", "--boot")
    out = []
    for line in done.stdout.splitlines():
        try:
            out.append(json.loads(line))
        except ValueError:
            continue
    return out


def wait_for(pred: Callable[[], bool], seconds: float) -> bool:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(POLL)
    return pred()


# -- the checks, in the order they run ----------------------------------------------------


def check_ready(target: Target, capture: Path, name: str = "ready") -> Check:
    p = show(target.unit, "ActiveState", "SubState", "Type", "ExecMainStartTimestampMonotonic",
             "ActiveEnterTimestampMonotonic")
    started = int(p.get("ExecMainStartTimestampMonotonic", "0")) / 1e6
    active = int(p.get("ActiveEnterTimestampMonotonic", "0")) / 1e6
    # candump's stamps are wall clock: the unit's wall timestamps, from its monotonic ones
    offset = time.time() - time.monotonic()
    after_start = [s for s in capture_setpoints(capture, target)
                   if s.wall >= started + offset - 0.5]
    first = after_start[0].wall - offset if after_start else None
    ok = (p.get("ActiveState"), p.get("SubState"), p.get("Type")) == ("active", "running",
                                                                    "notify") \
        and first is not None and started < first <= active
    return Check(name, ok, f"{p.get('ActiveState')} ({p.get('SubState')}), Type="
                 f"{p.get('Type')}; process started {started:.3f} s, first setpoint "
                 f"{first if first is None else round(first, 3)} s, active {active:.3f} s "
                 "(CLOCK_MONOTONIC)")


def read_status(seconds: float) -> list[str]:
    modes: list[str] = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        mode = status_mode(show(UNIT, "StatusText").get("StatusText", ""))
        if mode is not None:
            modes.append(mode)
        time.sleep(POLL)
    return modes


def check_status(polled: list[str], lines: Sequence[dict[str, str]]) -> Check:
    ok, detail = status_follows(polled, journal_modes(lines))
    return Check("status", ok, detail)


def check_events(lines: Sequence[dict[str, str]]) -> Check:
    kinds = sorted({f["event"] for f in lines})
    coded = [f for f in lines if f.get("event") == "mode" and f.get("code")]
    ok = bool(coded) and "ready" in kinds
    return Check("events", ok, f"{len(lines)} event lines ({', '.join(kinds)}); "
                               f"{len(coded)} mode changes with a code")


def check_watchdog(capture: Path, hil_out: Path, hil: subprocess.Popen[str]) -> Check:
    before = show(UNIT, "MainPID", "NRestarts")
    pid, restarts = int(before["MainPID"]), int(before["NRestarts"])
    t_stop = time.time()
    os.kill(pid, signal.SIGSTOP)

    def back() -> bool:
        now = show(UNIT, "NRestarts", "ActiveState")
        return int(now["NRestarts"]) > restarts and now["ActiveState"] == "active"

    restarted = wait_for(back, RESTART_WAIT)
    after = show(UNIT, "MainPID", "NRestarts", "Result")
    log = sh("journalctl", "--unit", UNIT, "--no-pager", "--output", "cat").stdout
    killed = "Watchdog timeout" in log
    time.sleep(1.0)  # the new daemon's first setpoints on the capture
    gap, first = setpoint_gap(capture_setpoints(capture, vehicle1()), t_stop - 0.2)
    hil.terminate()  # the HIL runs until told to stop; it writes its record then
    hil.wait(timeout=120)
    dbw = _hil_dbw_codes(hil_out)
    fell_back = "FALLBACK_STALE" in dbw
    ok = (restarted and killed and int(after["MainPID"]) != pid and gap >= WATCHDOG * 0.5
          and first is not None and not first.engaged and fell_back)
    return Check("watchdog", ok, f"pid {pid} -> {after['MainPID']}, NRestarts {restarts} -> "
                 f"{after['NRestarts']}, journal says watchdog timeout: {killed}; setpoints "
                 f"paused {gap:.2f} s on the bus, the first after it "
                 f"{'engaged' if first and first.engaged else 'disengaged'}; the HIL's "
                 f"drive-by-wire: {', '.join(dbw) or 'no event'}")


def _hil_dbw_codes(hil_out: Path) -> list[str]:
    path = hil_out / "hil.json"
    if not path.exists():
        return []
    doc = json.loads(path.read_text())
    return [e["code"] for e in doc.get("dbw_events", [])]


def check_stop(target: Target, capture: Path, name: str = "stop") -> Check:
    t0 = time.monotonic()
    t_wall = time.time()
    done = sh("systemctl", "stop", target.unit, timeout=30)
    took = time.monotonic() - t0
    p = show(target.unit, "Result", "ExecMainStatus", "ActiveState")
    time.sleep(0.5)  # candump writes the last frames
    sp = capture_setpoints(capture, target)
    last = sp[-1] if sp else None
    kind = "none" if last is None else "the shutdown frame" if last.shutdown else \
        "engaged" if last.engaged else "disengaged but not OFF"
    ok = (done.returncode == 0 and took < TIMEOUT_STOP and p.get("Result") == "success"
          and p.get("ExecMainStatus") == "0" and last is not None and last.wall >= t_wall
          and last.shutdown)
    return Check(name, ok, f"systemctl stop took {took:.2f} s (TimeoutStopSec "
                 f"{TIMEOUT_STOP:g} s), Result={p.get('Result')}, exit status "
                 f"{p.get('ExecMainStatus')}; last setpoint {kind}"
                 f"{'' if last is None else f' {last.wall - t_wall:+.3f} s after the stop'}")


def check_logger() -> Check:
    restarts = show(LOGGER, "NRestarts").get("NRestarts")
    sh("systemctl", "stop", LOGGER, timeout=30)
    logs = sorted(Path("/var/log/cacc").glob(f"{CHANNEL}-*.log"))
    if not logs:
        return Check("logger", False, "no /var/log/cacc/can0-*.log")
    done = sh(str(PREFIX / "cacc"), "replay", str(logs[-1]), "--config", str(CONFIG),
              "--json", timeout=600)
    frames = read_log(logs[-1])
    logged = setpoints(frames, vehicle1().setpoint)
    ok, detail = replayed(done.returncode, done.stdout, done.stderr)
    return Check("logger", ok and bool(logged),
                 f"{len(logs)} log(s), the logger restarted {restarts} time(s); {logs[-1]}: "
                 f"{len(frames)} frames, {len(logged)} setpoints; {detail}")


def replayed(code: int, stdout: str, stderr: str) -> tuple[bool, str]:
    """``cacc replay --json``'s verdict: it replayed the log's ticks (0 identical, 1 with a
    first divergence), or it could not (no ticks, an error)."""
    try:
        doc = json.loads(stdout)
    except ValueError:
        return False, f"cacc replay exit {code}: {(stderr or stdout).strip()[-300:]}"
    first = doc.get("first_divergence")
    what = "identical" if doc.get("identical") else \
        f"{doc.get('differing')} differing, first at tick {first and first['tick']}"
    warned = "; ".join(doc.get("warnings") or [])
    return code in (0, 1) and doc.get("ticks", 0) > 0, \
        f"cacc replay: {doc.get('ticks')} ticks replayed, {what}" + \
        (f" (warnings: {warned})" if warned else "")


def check_security() -> tuple[Check, str]:
    done = sh("systemd-analyze", "security", UNIT, "--no-pager")
    score = exposure(done.stdout)
    ok = score is not None and score <= EXPOSURE_MAX
    return Check("security", ok, f"exposure {score} (at most {EXPOSURE_MAX:g})"), done.stdout


def run_checks(out: Path, capture: Path) -> list[Check]:
    target = vehicle1()
    checks = [check_ready(target, capture),
              ordering(journal_entries(), target.unit, target.can_ups)]
    hil_out = out / "hil"
    with open(out / "hil.log", "w") as log:
        hil = subprocess.Popen([str(PREFIX / "cacc"), "hil", "--scenario", HIL_SCENARIO,
                                "--channel", CHANNEL, "--out", str(hil_out),
                                "--time-scale", f"{TIME_SCALE:g}"],
                               stdout=log, stderr=subprocess.STDOUT, text=True)
    try:
        polled = read_status(STATUS_SECONDS)
        lines = daemon_lines()  # the journal's event lines up to now, for both checks
        checks += [check_status(polled, lines), check_events(lines),
                   check_watchdog(capture, hil_out, hil)]
    finally:
        if hil.poll() is None:
            hil.kill()
    security, table = check_security()
    (out / "security.txt").write_text(table)
    checks += [check_stop(target, capture), check_logger(), security]
    return checks


def run_several_buses(out: Path, capture: Path, script: Path) -> list[Check]:
    """docs/deployment.md's second block (``script``: the sedan on can0-can2), then its
    daemon's READY, ordering and stop."""
    log = out / "install-several-buses.log"
    with open(log, "w") as f:
        done = subprocess.run(["bash", "-x", str(script)], stdout=f, stderr=subprocess.STDOUT,
                              timeout=INSTALL_TIMEOUT)
    installed = Check("sedan install", done.returncode == 0,
                      f"{script.name}: exit {done.returncode} (each command in {log.name})")
    if not installed.ok:
        return [installed]
    target = profile_target(SEDAN_CONFIG)
    return [installed, check_ready(target, capture, "sedan ready"),
            ordering(journal_entries(), target.unit, target.can_ups, "sedan ordering"),
            check_stop(target, capture, "sedan stop")]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m cacc_hil.suites.deploy_checks",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--capture", required=True, type=Path, help="candump -L of the buses")
    ap.add_argument("--several-buses", type=Path, metavar="SCRIPT",
                    help="then run SCRIPT (the sedan's install) and check its daemon")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    checks: list[Check] = []
    try:
        checks += run_checks(args.out, args.capture)
        if args.several_buses is not None:
            checks += run_several_buses(args.out, args.capture, args.several_buses)
    except Exception as err:  # the verdict file must say what broke
        checks.append(Check("checks", False, f"{type(err).__name__}: {err}"))
    doc = {"checks": [dataclasses.asdict(c) for c in checks],
           "seconds": round(time.monotonic() - t0, 1)}
    (args.out / "deploy.json").write_text(json.dumps(doc, indent=1))
    for c in checks:
        print(f"{'ok  ' if c.ok else 'FAIL'} {c.name}: {c.detail}")
    return 0 if all(c.ok for c in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
