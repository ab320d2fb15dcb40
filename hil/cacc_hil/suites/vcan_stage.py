"""The real-SocketCAN stage: the reference scenarios on kernel vcan channels, checked with
can-utils.

    python -m cacc_hil.suites.vcan_stage --out DIR [--time-scale K] [--scenario NAME ...]

Runs where the kernel has SocketCAN and vcan: a Linux machine after ``modprobe vcan``, or
the test VM (``cacc_hil.suites.vm``). Missing channels (vcan1..vcanN, and vcanN-LOGICAL for a
profile's other channels) are created when running as root. A scenario ``NAME@PROFILE`` runs
every follower on that vehicle profile (``experiment-2@sedan``: the car's own DBCs, its
checksums, three channels). For each scenario it

* captures every channel with ``candump -L`` while ``cacc bench --bus socketcan`` runs;
* sends one setpoint with a corrupted checksum with ``cansend`` on vehicle 1's setpoint
  channel (vcan1) while vehicle 1 is in CACC, and checks that the drive-by-wire emulation
  rejected it and kept its state;
* applies the bench acceptance checks (``cacc_hil.report.acceptance``: metrics, agreement with the
  simulation, sd_notify READY / watchdog / STOPPING, exit codes, frames);
* decodes every line of each capture with its channel's DBCs as ``cantools decode`` does,
  runs ``cantools decode`` itself on one line of every frame id and on the newest setpoint
  (all must decode), and checks that the last setpoint each daemon left on the bus is its
  disengaged shutdown frame.

With ``--pace-reference`` each scenario's time scale follows the CPUs' measured speed, and
a run that failed with an overload after the CPUs slowed under it is made again slower
(``cacc_hil.platform.pace.run_paced``); ``stage.json`` keeps the replaced run's summary.

Writes ``DIR/stage.json`` and exits 0 when every check passed. With ``--defer-captures``
(the VM) the last step is left to ``finish_captures(DIR)``, which the host runs on the
same capture files once the guest is done: decoding them is pure, and on an emulated CPU it
took a minute and a half of the stage.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import signal
import subprocess
import sys
import time
import traceback
from dataclasses import dataclass
from functools import partial
from pathlib import Path

from cacc import records
from cacc.contract import AccelSetpoint, Codec
from cacc.errors import BenchError
from cacc.modes import Mode
from cacc.scenario import Scenario, load_scenario, with_profile
from cacc_hil.bus.buses import native_vcan
from cacc_hil.hil_records import read_summary
from cacc_hil.platform import pace
from cacc_hil.platform.retry import until_valid
from cacc_hil.report import acceptance
from cacc_hil.report.judge import build_report
from cacc_hil.report.parse import started_wall
from cacc_hil.report.record import BenchReport
from cacc_hil.run import BenchRun, follower_buses, resolved_profile, run_bench
from cacc_hil.suites.captures import ChannelDbc, capture_checks, channel_dbcs, setpoint_bus
from cacc_hil.suites.stage_record import (
    Phases,
    RawSocketProbe,
    ScenarioResult,
    Stage,
    StageLoad,
    TickFigures,
)
from cacc_hil.world.injector import CRC_FLIP
from cacc_hil.world.wiring import Wiring

# NAME or NAME@PROFILE; the sedan's: its three channels and its checksums on kernel vcan
SCENARIOS = ("paper-5", "experiment-2", "experiment-2@sedan")
INJECT_AT = 5.0  # s of scenario time: vehicle 1 is in CACC by then in both scenarios
CORRUPT_SETPOINT = AccelSetpoint(mode=2, engaged=True, takeover_request=False,
                                 accel_cmd=1.5)  # would be a visible jump if applied
# bytes of socket receive buffer for each candump (its -r; beyond net.core.rmem_max as root).
# It runs under the default scheduler beside a bench under SCHED_FIFO and writes to a file
# (on the VM the host's, over 9p): it can be off the CPU for seconds. The kernel's default
# buffer (212992) holds about 250 frames, a third of a second of a channel's traffic in real
# time; this one about 5000
CANDUMP_RCVBUF = 4 << 20
ATTEMPTS = 2  # runs of a scenario before a platform stall counts as a failure
# SCHED_FIFO for the kernel's softirq threads where the stage may set it (the VM): above the
# bench's processes (BENCH_FIFO), below the freeze probe. vcan delivers a frame from its
# CPU's backlog in a softirq; on a loaded CPU the kernel hands those to ksoftirqd, an
# ordinary thread that the bench's SCHED_FIFO processes then starve. In the 12x guest
# frames reached their readers up to 20 ms (scenario time) after their stamps, out of order,
# and four drive-by-wires fell back on setpoints that were late only inside the kernel.
# A real-time vehicle PC gives its softirq and IRQ threads priorities above its controller
# for the same reason.
SOFTIRQ_FIFO = 30
# the HIL is the plant: when the daemons' start-up loads every CPU (an emulated machine),
# it must not be the one that waits, so it runs under SCHED_FIFO from its first instruction,
# at this priority; once it runs, run_bench raises it to BENCH_FIFO with every other process
HIL_FIFO = 10


IFNAME_MAX = 15  # characters of a Linux interface name (IFNAMSIZ 16, with its NUL)


def ensure_channels(names: list[str]) -> None:
    if native_vcan(names):
        return
    long = [n for n in names if len(n) > IFNAME_MAX]
    if long:
        raise SystemExit(f"vcan channels {long}: longer than an interface name may be "
                         f"({IFNAME_MAX} characters); give the profile's channels shorter names")
    if os.geteuid() != 0:
        raise SystemExit(f"vcan channels {names} missing; as root: modprobe vcan, then "
                         "ip link add dev vcanN type vcan && ip link set up vcanN")
    subprocess.run(["modprobe", "vcan"], check=True)
    for n in names:
        if not Path(f"/sys/class/net/{n}").exists():
            subprocess.run(["ip", "link", "add", "dev", n, "type", "vcan"], check=True)
        subprocess.run(["ip", "link", "set", "up", n], check=True)
    if not native_vcan(names):
        raise SystemExit(f"vcan channels {names} are still not usable")


def split_spec(spec: str) -> tuple[str, str | None]:
    """A stage scenario ``NAME`` or ``NAME@PROFILE``: (scenario, profile or None)."""
    name, _, profile = spec.partition("@")
    return name, profile or None


def corrupted_setpoint(codec: Codec, sc: Scenario | None = None) -> str:
    """The ``cansend`` frame (ID#DATA) of vehicle 1's setpoint with its checksum broken:
    an engaged 1.5 m/s^2, a visible jump if it were applied, with byte 0 changed (the E2E
    CRC of our contract; a data byte under the car's checksum otherwise), as the fault
    catalogue's corrupt_crc changes it."""
    wiring = None if sc is None else Wiring.of(sc.followers[0].config)
    vehicle = None if wiring is None else wiring.vehicle
    if vehicle is None or vehicle.setpoint is None:
        fid, extended = codec.frame_id("ACC_SETPOINT"), False
        data = bytearray(codec.encode("ACC_SETPOINT", CORRUPT_SETPOINT, 3))
    else:
        sp = CORRUPT_SETPOINT
        _ch, fid, payload = vehicle.encode_setpoint(Mode(sp.mode), sp.engaged,
                                                    sp.takeover_request, sp.accel_cmd, 3)
        data, extended = bytearray(payload), vehicle.setpoint_extended
    data[0] ^= CRC_FLIP
    return f"{fid:08X}#{data.hex().upper()}" if extended else \
        f"{fid:03X}#{data.hex().upper()}"


# --short: what an emulated machine runs, each scenario as far as its checks need. paper-5
# has converged by 18 s (every speed within 0.3 mm/s of 9); experiment-2's first step up,
# its overshoot and the follower settled on the leader's 4.5 m/s lie within 23 s (the rest
# repeats the steps at other speeds)
SHORT = {"paper-5": 20.0, "experiment-2": 23.0}


def run_scenario(spec: str, out: Path, time_scale: float, short: bool = False,
                 attempts: int = ATTEMPTS, plot: bool = True,
                 defer_captures: bool = False, first_attempt: int = 0) -> ScenarioResult:
    """``spec`` (NAME or NAME@PROFILE) at ``time_scale`` into ``out/spec/runK`` (K from
    ``first_attempt``), made again only after a platform stall, up to ``attempts`` runs: the
    last run's checks."""
    codec = Codec()
    name, given = split_spec(spec)
    profile = resolved_profile(given)
    sc = with_profile(load_scenario(name), profile)
    source = _scenario_source(spec, sc, out, short)
    names = [bus for buses in follower_buses(sc) for bus in buses]
    ensure_channels(names)
    frame, target = corrupted_setpoint(codec, sc), setpoint_bus(sc, codec)
    channels = channel_dbcs(sc, codec)
    injected: list[str] = []

    def inject(run: BenchRun) -> None:
        subprocess.run(["cansend", target, frame], check=True)
        injected.append(frame)

    def attempt(k: int) -> ScenarioResult:
        where = out / spec / f"run{k}"
        (where / "logs").mkdir(parents=True, exist_ok=True)
        # candump records the channels (in place of the bench's Python recorder, which
        # would cost the emulated CPUs as much as the HIL)
        dumps = {n: where / "logs" / f"{n}.log" for n in names}
        capture_logs = {n: str(p.relative_to(out)) for n, p in dumps.items()}
        cds = _start_candumps(dumps)
        injected.clear()
        t_run, wall_run = time.monotonic(), time.time()
        try:
            # no cpu_dma_latency hold in the guest: an emulated CPU that polls when idle
            # costs the emulator a host core instead of halting
            run = run_bench(source, where, progress=None, bus="socketcan",
                            actions={INJECT_AT: inject}, time_scale=time_scale, record=False,
                            hil_fifo=HIL_FIFO if os.geteuid() == 0 else None,
                            dma_latency=None, profile=profile)
        except BenchError as err:  # fails this scenario, not the stage
            return dataclasses.replace(not_run(sc, time_scale, time.monotonic() - t_run, err),
                                       capture_logs=capture_logs, attempt=k, profile=profile)
        finally:
            for cd in cds:
                cd.send_signal(signal.SIGINT)
                cd.wait(5)
        run.logs = list(dumps.values())
        result = _judged(run, dumps, Injected(frame, target, injected), channels, plot,
                         defer_captures, (t_run, wall_run))
        return dataclasses.replace(result, capture_logs=capture_logs, attempt=k,
                                   profile=profile)

    final, discarded = until_valid(lambda k: attempt(first_attempt + k),
                                   lambda r: not r.machine_spoiled, attempts)
    spoiled = ([f"every one of {attempts} run(s) had a platform stall"]
               if final.machine_spoiled else [])
    return dataclasses.replace(final, discarded_runs=[a.platform_stalls for a in discarded],
                               problems=final.problems + spoiled)


def _scenario_source(spec: str, sc: Scenario, out: Path, short: bool) -> str:
    """The scenario file the bench runs for ``spec``: with ``short``, one derived from
    ``sc`` that ends where its checks need (SHORT), written to ``out/SPEC/NAME.yaml``."""
    if not (short and sc.name in SHORT):
        return sc.source
    (out / spec).mkdir(parents=True, exist_ok=True)
    derived = out / spec / f"{sc.name}.yaml"
    derived.write_text(f"base: {Path(sc.source).resolve()}\nduration: {SHORT[sc.name]}\n")
    return str(derived)


@dataclass
class Injected:
    """The corrupted setpoint: its ``cansend`` frame, the bus, and each time it was sent."""

    frame: str
    bus: str
    sent: list[str]


def _start_candumps(dumps: dict[str, Path]) -> list[subprocess.Popen[bytes]]:
    """candump -L on each channel into its log."""
    cds = [subprocess.Popen(["candump", "-L", "-r", str(CANDUMP_RCVBUF), n],
                            stdout=open(p, "w"),  # noqa: SIM115
                            stderr=subprocess.DEVNULL) for n, p in dumps.items()]
    time.sleep(0.5)  # candump has its socket open before the first frame
    return cds


def _judged(run: BenchRun, dumps: dict[str, Path], injected: Injected,
            channels: dict[str, ChannelDbc], plot: bool, defer_captures: bool,
            started: tuple[float, float]) -> ScenarioResult:
    """The report and the stage's checks of a finished run, with the time each phase took
    (``started``: the run's start on the monotonic and the wall clock)."""
    t_report = t_checks = time.monotonic()
    try:
        report = build_report(run, plot=plot)
        t_checks = time.monotonic()
        result = _checks(run, report, dumps, injected, channels, defer_captures)
    except Exception as err:  # a fault of the checks fails this scenario, not the stage
        result = unjudged(run, err)
    return dataclasses.replace(result, phases_s=phases(run, *started, t_report, t_checks))


def unjudged(run: BenchRun, err: Exception) -> ScenarioResult:
    """The result of a run whose report or checks raised: a failure that names the error,
    its traceback on stderr, so that the stage goes on with its other scenarios and writes
    ``stage.json``. Never made again: neither a platform stall nor an overload."""
    traceback.print_exception(err)
    return failed(run.scenario.name, run.scenario.duration, run.wall_seconds, run.time_scale,
                  f"the stage's report or checks raised {type(err).__name__}: {err} "
                  "(its traceback is on stderr)")


def not_run(sc: Scenario, time_scale: float, wall_seconds: float,
            err: BenchError) -> ScenarioResult:
    """The result of a run that the bench could not finish (its HIL exited early or ran
    out of time): this scenario fails with the bench's line, which names the log to read,
    and the stage goes on. Never made again: nothing was measured to call a stall."""
    return failed(sc.name, sc.duration, wall_seconds, time_scale,
                  f"the bench could not run it: {err}")


def failed(name: str, duration: float, wall_seconds: float, time_scale: float,
           problem: str) -> ScenarioResult:
    return ScenarioResult(name, valid=False, machine_spoiled=False, problems=[problem],
                          platform_stalls=[], overloads=[],
                          wall_seconds=round(wall_seconds, 2), time_scale=time_scale,
                          duration=duration, captures={})  # nothing left for finish_captures


def phases(run: BenchRun, t_run: float, wall_run: float, t_report: float,
           t_checks: float) -> Phases:
    """Wall seconds of a run's parts, from its start: where an emulated machine's time goes."""
    ready = [p.notify.first("READY=1") for p in run.procs if p.notify is not None]
    known = [r for r in ready if r is not None]
    started = started_wall(run)
    now = time.monotonic()
    return Phases(daemons_ready=(round(max(known) - t_run, 1)
                                 if known and len(known) == len(ready) else None),
                  hil_started=None if started is None else round(started - wall_run, 1),
                  run=round(t_report - t_run, 1), report=round(t_checks - t_report, 1),
                  checks=round(now - t_checks, 1))


def _checks(run: BenchRun, report: BenchReport, dumps: dict[str, Path], injected: Injected,
            channels: dict[str, ChannelDbc], defer_captures: bool) -> ScenarioResult:
    problems = acceptance.check(run, report)
    sp = read_summary(run.out).frames[0].setpoints
    if not injected.sent:
        problems.append(f"the corrupted setpoint {injected.frame} was not sent")
    if sp.get("crc", 0) != 1:
        problems.append(f"drive-by-wire counted {sp.get('crc', 0)} CRC errors, expected 1")
    captures, decode_s = None, None
    if not defer_captures:
        t_decode = time.monotonic()
        captures, more = capture_checks(dumps, channels, injected.frame, injected.bus)
        problems += more
        decode_s = round(time.monotonic() - t_decode, 1)
    ld = report.load
    return ScenarioResult(
        run.scenario.name, valid=report.valid, machine_spoiled=report.machine_spoiled,
        problems=problems, platform_stalls=report.platform_stalls,
        overloads=report.overloads, wall_seconds=report.wall_seconds,
        time_scale=run.time_scale, duration=run.scenario.duration, captures=captures,
        metrics=report.metrics, agreement=report.agreement, sd_notify=report.sd_notify,
        tick={n: TickFigures(d.late_p50_ms, d.late_p99_ms, d.late_max_ms, d.compute_p99_ms,
                             d.overruns) for n, d in report.daemons.items()},
        hil_deadline=report.hil.deadline, dbw_setpoints_vehicle1=sp,
        corrupted_frame=injected.frame, corrupted_on=injected.bus,
        processes=report.processes, decode_seconds=decode_s,
        # the machine over the scenario: what a time scale left of its CPUs (platform.pace)
        load=None if ld is None else StageLoad(ld.machine_busy, ld.bench_cores, ld.steal))


def finish_captures(out: Path) -> tuple[int, str]:
    """The capture checks a ``--defer-captures`` stage left in ``out/stage.json``, run here
    on its capture files; the document updated with them. Returns the stage's exit code
    and its summary lines."""
    path = out / "stage.json"
    doc = records.read(Stage, path)
    codec = Codec()
    for n, r in doc.scenarios.items():
        if r.captures is not None:
            continue
        t0 = time.monotonic()
        dumps = {ch: out / rel for ch, rel in r.capture_logs.items()}
        sc = with_profile(load_scenario(r.scenario), r.profile)
        captures, more = capture_checks(dumps, channel_dbcs(sc, codec), r.corrupted_frame,
                                        r.corrupted_on)
        doc.scenarios[n] = dataclasses.replace(
            r, captures=captures, problems=r.problems + more,
            decode_seconds=round(time.monotonic() - t0, 1),
            captures_checked="after the stage, outside it")
    records.write(doc, path)
    return _verdict(doc)


def _verdict(doc: Stage) -> tuple[int, str]:
    lines, failed = [], False
    for n, r in doc.scenarios.items():
        status = "ok" if not r.problems else "FAILED"
        lines.append(f"{n}: {status} ({r.wall_seconds:.0f} s wall at "
                     f"{r.time_scale:g}x{_paced(r.pace)}{_busy(r.load)})")
        lines += [f"  - {p}" for p in r.problems] + _repaced(r)
        failed |= bool(r.problems)
    raw = doc.raw_can_socket_without_capabilities
    lines.append(f"raw CAN socket as nobody without capabilities: {raw}")
    return (1 if failed or raw.ok is False else 0), "\n".join(lines)


def _paced(p: pace.Pace | None) -> str:
    if not p:
        return ""
    capped = f", capped at {p.time_scale:g}x" if p.capped else ""
    return f": CPUs at {p.rate:g} rounds/s, reference {p.reference:g}{capped}"


def _busy(ld: StageLoad | None) -> str:
    if not ld or ld.machine_busy is None:
        return ""
    return f"; CPUs {ld.machine_busy:.0%} busy in the scenario"


def _repaced(r: ScenarioResult) -> list[str]:
    """What a second measurement of the CPUs after an overloaded run did (``run_paced``)."""
    old, after, now = r.replaced, r.pace_after, r.pace
    if old is not None and old.pace is not None and now is not None:
        return [f"  made again: the run at {old.time_scale:g}x had "
                f"{len(old.overloads)} overload(s), its CPUs at {old.pace.rate:g} rounds/s "
                f"before it and {now.rate:g} after ({old.problems[0]}; run{old.attempt})"]
    if after is not None and now is not None:
        return [f"  CPUs at {after.rate:g} rounds/s after the run, {now.rate:g} "
                "before it: not slower by enough for a larger scale (pace.SLOWED), not made "
                "again"]
    return []


RAW_SOCKET_PROBE = ("import socket, struct; s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, "
                    "socket.CAN_RAW); s.bind(('vcan1',)); "
                    "s.send(struct.pack('<IB3x8s', 0x7F1, 8, bytes(8))); print('ok')")


def raise_softirq_threads(priority: int) -> dict[str, int | None]:
    """Put every ksoftirqd/N under SCHED_FIFO ``priority``; thread -> priority set (None:
    refused)."""
    out: dict[str, int | None] = {}
    for d in Path("/proc").iterdir():
        try:
            comm = (d / "comm").read_text().strip() if d.name.isdigit() else ""
        except OSError:
            continue
        if comm.startswith("ksoftirqd/"):
            try:
                os.sched_setscheduler(int(d.name), os.SCHED_FIFO, os.sched_param(priority))
                out[comm] = priority
            except OSError:
                out[comm] = None
    return out


def raw_socket_without_capabilities() -> RawSocketProbe:
    """Open, bind and send on a raw CAN socket as nobody with every capability dropped: what
    the systemd unit relies on when it grants none but CAP_SYS_NICE."""
    if os.geteuid() != 0 or shutil.which("setpriv") is None:
        return RawSocketProbe(None, why="needs root and setpriv to drop to nobody")
    cmd = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", "--inh-caps=-all",
           "--bounding-set=-all", "--no-new-privs", "/usr/bin/python3", "-c", RAW_SOCKET_PROBE]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    return RawSocketProbe(done.returncode == 0 and done.stdout.strip() == "ok",
                          output=(done.stdout + done.stderr).strip()[-500:])


def _named_scale(text: str) -> tuple[str, float]:
    name, _, k = text.partition("=")
    try:
        if name and float(k) > 0:
            return name, float(k)
    except ValueError:
        pass
    raise argparse.ArgumentTypeError(f"{text!r}: expected NAME=K with K > 0, e.g. paper-5=12")


def scenario_pace(base: float, reference: float | None, cap: float) -> pace.Pace | None:
    """How to stretch the next scenario's time scale ``base``: by how much slower than the
    ``reference`` rate this machine's CPUs run just now (``cacc_hil.platform.pace``); None without a
    reference (the scenario runs at ``base``). Measured before each scenario: a process
    that starts beside the machine mid-stage slows the next one."""
    if reference is None:
        return None
    return pace.time_scale_for(pace.cpu_rate(), reference, base, cap)


def _run_at(name: str, args: argparse.Namespace, time_scale: float,
            first_attempt: int) -> ScenarioResult:
    return run_scenario(name, args.out, time_scale, args.short, args.attempts,
                        plot=not args.short, defer_captures=args.defer_captures,
                        first_attempt=first_attempt)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m cacc_hil.suites.vcan_stage", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--time-scale", type=float, default=1.0, metavar="K")
    ap.add_argument("--scale", type=_named_scale, action="append", metavar="NAME=K",
                    help="scenario NAME's own --time-scale")
    ap.add_argument("--short", action="store_true",
                    help="shorter runs for emulated machines: " + ", ".join(
                        f"{n} up to t = {d:g} s" for n, d in SHORT.items()) + "; no plots")
    ap.add_argument("--scenario", action="append", help=f"default: {', '.join(SCENARIOS)}")
    ap.add_argument("--attempts", type=int, default=ATTEMPTS,
                    help="runs of a scenario before a platform stall fails it")
    ap.add_argument("--defer-captures", action="store_true",
                    help="leave decoding the captures to finish_captures(DIR), run "
                    "after the stage (the VM's host: the same checks, off the emulated CPUs)")
    ap.add_argument("--pace-reference", type=float, metavar="RATE",
                    help="before each scenario, measure the CPUs' rate (python -m "
                    "cacc_hil.platform.pace) and stretch --time-scale by RATE / rate when slower")
    ap.add_argument("--max-time-scale", type=float, default=60.0, metavar="K",
                    help="the most --pace-reference may stretch the time scale to")
    ap.add_argument("--softirq-fifo", type=int, metavar="PRIO",
                    help="first put the kernel's ksoftirqd threads under SCHED_FIFO PRIO "
                    f"(the VM: {SOFTIRQ_FIFO}); changes the machine until reboot")
    args = ap.parse_args(argv)
    for tool in ("candump", "cansend"):
        if shutil.which(tool) is None:
            raise SystemExit(f"{tool} not found: install can-utils")
    softirq = None if args.softirq_fifo is None else raise_softirq_threads(args.softirq_fifo)
    t0 = time.monotonic()
    results = {}
    bases = dict(args.scale or [])
    for n in args.scenario or SCENARIOS:
        base = bases.get(n, args.time_scale)
        results[n] = pace.run_paced(
            partial(scenario_pace, base, args.pace_reference, args.max_time_scale),
            partial(_run_at, n, args), base)
    ensure_channels(["vcan1"])
    raw = raw_socket_without_capabilities()
    doc = Stage(wall_seconds=round(time.monotonic() - t0, 1), kernel=os.uname().release,
                time_scales={n: r.time_scale for n, r in results.items()}, short=args.short,
                raw_can_socket_without_capabilities=raw, softirq_fifo=softirq,
                scenarios=results)
    args.out.mkdir(parents=True, exist_ok=True)
    records.write(doc, args.out / "stage.json")
    code, summary = _verdict(doc)
    print(summary)
    if args.defer_captures:
        print("captures: left to finish_captures (not yet checked)")
    return code


if __name__ == "__main__":
    sys.exit(main())
