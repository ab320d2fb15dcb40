"""``cacc bench``: a whole platoon on the bench, as real processes.

Brings up one channel per follower, records each to a candump log, starts the HIL and one
``caccd`` per follower, runs the scenario in real time with a progress bar, stops everything
with SIGTERM and checks that every process exited, then writes the report.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from cacc.contract import channel_name
from cacc.errors import BenchError
from cacc.scenario import Scenario, load_scenario, with_profile
from cacc_hil.bus.buses import Channels, bring_up
from cacc_hil.bus.recorder import Recorder
from cacc_hil.hil_records import Progress, read_event
from cacc_hil.notify import WATCHDOG_USEC, DaemonNotify, NotifyRecorder
from cacc_hil.platform.clockmap import started_mono
from cacc_hil.platform.load import LoadMonitor, MachineSample
from cacc_hil.world.wiring import Wiring, follower_profile
from caccd.events import Realtime
from caccd.rt import hold_dma_latency

STOP_GRACE = 3.0  # s a process may take to exit after SIGTERM
MARGIN = 30.0  # s of wall time beyond start timeout + duration before giving up
POLL = 0.05  # s between looks at the HIL's progress and the processes' start-up
# one BLAS thread per process: numpy's worker threads spin while they wait, and a spinning
# thread beside a SCHED_FIFO one starves it (the gains are small matrices anyway)
SINGLE_THREADED = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}


@dataclass
class Proc:
    name: str
    popen: subprocess.Popen[str]
    log: Path
    exit_code: int | None = None
    exit_seconds: float | None = None
    killed: bool = False
    output: IO[str] | None = None  # the log file the process writes, closed once it exited
    notify: DaemonNotify | None = None  # a daemon's sd_notify record


@dataclass
class BenchRun:
    """A bench run in progress or done; ``daemon(i)`` is follower i's caccd process."""

    scenario: Scenario
    out: Path
    interface: str
    names: list[str]  # each follower's first channel (vcanN): its daemon's and logs' name
    procs: list[Proc] = field(default_factory=list)
    # each follower's channels, in its profile's order (the first is ``names``')
    buses: list[list[str]] = field(default_factory=list)
    profile: str | None = None  # the profile every follower ran on (None: their configs')
    logs: list[Path] = field(default_factory=list)
    hil_events: list[str] = field(default_factory=list)
    wall_seconds: float = 0.0
    server_exit_codes: list[int | None] = field(default_factory=list)
    time_scale: float = 1.0  # wall seconds per scenario second
    process_faults: list[dict[str, object]] = field(default_factory=list)  # as applied
    relay_dropped: dict[str, int] = field(default_factory=dict)  # frames a slow reader lost
    relay_realtime: list[Realtime] = field(default_factory=list)  # its realtime lines
    load: list[MachineSample] = field(default_factory=list)  # the machine, every LoadMonitor.period
    fifo: int | None = None  # the SCHED_FIFO priority the bench's processes ran at
    # the cpu_dma_latency held while the bench ran (us), or why none was: "off" or refused
    dma_latency: int | None = None
    dma_latency_note: str = "off"
    # wall-time gaps in which the machine ran nothing (load.FreezeProbe); None: not probed
    freezes: list[tuple[float, float]] | None = None
    notify: NotifyRecorder | None = None  # systemd's side of the daemons' sd_notify

    def daemon(self, vehicle: int) -> Proc:
        return self.procs[vehicle - 1]

    def wire(self, i: int) -> Wiring:
        """Follower i's (0: vehicle 1) channels as its profile lays them out."""
        return Wiring.of(self.scenario.followers[i].config)

    def capture(self, i: int, k: int) -> Path | None:
        """The recording of follower i's channel k (its profile's order), if there is one."""
        names = self.buses[i] if self.buses else [self.names[i]]
        return next((p for p in self.logs if p.stem == names[k]), None)

    @property
    def all_exited(self) -> bool:
        return all(p.exit_code is not None and not p.killed for p in self.procs)


def _progress(t: float, total: float, stream: IO[str]) -> None:
    width = 40
    done = min(1.0, t / total) if total else 1.0
    bar = "#" * int(done * width)
    stream.write(f"\r  [{bar:<{width}}] {t:5.1f} / {total:g} s")
    stream.flush()


def _stop(p: Proc, grace: float = STOP_GRACE) -> None:
    _stop_all([p], grace)


def _stop_all(procs: list[Proc], grace: float = STOP_GRACE) -> None:
    """SIGTERM to all at once (a platoon stops together: one by one, each follower would
    first lose its predecessor's V2V and fall back), then wait for each."""
    t0 = time.monotonic()
    running = [p for p in procs if p.popen.poll() is None]
    for p in running:
        p.popen.send_signal(signal.SIGTERM)
    for p in running:
        try:
            p.popen.wait(max(0.0, grace - (time.monotonic() - t0)))
        except subprocess.TimeoutExpired:
            p.popen.kill()
            p.popen.wait()
            p.killed = True
        p.exit_seconds = time.monotonic() - t0
    for p in procs:
        _closed(p)


def _closed(p: Proc) -> None:
    p.exit_code = p.popen.returncode
    if p.output is not None:
        p.output.close()


Action = Callable[["BenchRun"], None]


BENCH_FIFO = 20  # SCHED_FIFO priority of the bench's processes, where it may raise them
# us held on /dev/cpu_dma_latency while a bench runs, where permitted: cyclictest's default
# (idle CPUs poll, a timer wakes its process at once). On this project's two-vCPU guests the
# host is slow to resume a halted vCPU in its bad hours: paper-5 without the hold saw 3-19 %
# of the CPUs' time stolen and 69-547 of 3060 HIL slots late, with it 0-1 % and 1-11 (docs/bench.md)
DMA_LATENCY_DEFAULT = 0


def raise_priority(pid: int, priority: int = BENCH_FIFO) -> bool:
    """Run ``pid``'s main thread under SCHED_FIFO: the emulated hardware (HIL, relay) must
    not wait behind other programs, and a vehicle PC runs its controller so too (the unit's
    CAP_SYS_NICE, ``realtime.sched_fifo_priority``). Raised from outside once the process
    runs, so that a start-up's spinning BLAS threads stay ordinary. Needs root or
    CAP_SYS_NICE; False without.

    The process's other threads (the relay's recording writer) go one priority below:
    they share the GIL with the main thread, and one left under the default scheduler can
    be held off its CPU by any busy program while it holds the GIL, and the main thread with
    it (a priority inversion); one priority below, only the bench's own can hold it off, as
    briefly as they run."""
    try:
        os.sched_setscheduler(pid, os.SCHED_FIFO, os.sched_param(priority))
        for tid in _threads(pid) - {pid}:
            with contextlib.suppress(ProcessLookupError):  # it ended meanwhile
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority - 1))
    except OSError:
        return False
    return True


def _threads(pid: int) -> set[int]:
    try:
        return {int(t) for t in os.listdir(f"/proc/{pid}/task")}
    except OSError:
        return set()


class _Priorities:
    """Each process the bench starts is watched at once and raised to SCHED_FIFO
    (BENCH_FIFO) once it runs, its start-up done (imports and first page faults are not
    real-time work), when ``enabled``."""

    def __init__(self, monitor: LoadMonitor, enabled: bool) -> None:
        self.monitor = monitor
        self.enabled = enabled
        self.raised: list[bool] = []
        self.waiting: list[tuple[int, Callable[[], bool]]] = []

    def started(self, name: str, pid: int, running: Callable[[], bool] = lambda: True) -> None:
        self.monitor.watch(name, pid)
        if self.enabled:
            self.waiting.append((pid, running))

    def raise_running(self) -> None:
        for item in [w for w in self.waiting if w[1]()]:
            self.waiting.remove(item)
            self.raised.append(raise_priority(item[0]))

    def fifo(self) -> int | None:
        """BENCH_FIFO if every process was raised, else None."""
        return BENCH_FIFO if self.raised and all(self.raised) and not self.waiting else None


def follower_buses(sc: Scenario) -> list[list[str]]:
    """Each follower's bus names, in its profile's channel order: vcanN for the first (the
    only one on the default profile), vcanN-LOGICAL for the others (vcan1-radar)."""
    out = []
    for n, f in enumerate(sc.followers, 1):
        logical = list(follower_profile(f.config).channels)
        out.append([channel_name(n)] + [f"{channel_name(n)}-{c}" for c in logical[1:]])
    return out


def resolved_profile(profile: str | None) -> str | None:
    """A profile as every follower's config names it: a shipped name as it is, a file by
    its absolute path (a config resolves a relative one against its own folder)."""
    if profile is not None and Path(profile).suffix in (".yaml", ".yml"):
        return str(Path(profile).resolve())
    return profile


def run_bench(name: str, out: Path, progress: IO[str] | None = sys.stderr,
              bus: str = "auto", actions: dict[float, Action] | None = None,
              time_scale: float = 1.0, record: bool = True,
              hil_fifo: int | None = None, priority: str = "auto",
              dma_latency: int | None = DMA_LATENCY_DEFAULT,
              profile: str | None = None,
              on_buses: Callable[[str, list[str], list[str]], Callable[[], None]] | None = None
              ) -> BenchRun:
    """Run scenario ``name``; ``actions`` maps scenario times to callbacks (fault injection
    by tests, e.g. killing a daemon), each called once when the HIL reports that time.

    Each channel is recorded to ``logs/vcanN.log``; with ``record=False`` the caller does
    that (candump -L on real SocketCAN) and fills ``run.logs`` before the report.
    ``hil_fifo`` runs the HIL under SCHED_FIFO at that priority. ``priority="auto"`` runs
    every process of the bench under SCHED_FIFO (BENCH_FIFO) where permitted (``run.fifo``
    says whether it did), ``"normal"`` leaves them under the default scheduler.
    ``dma_latency`` (us, None: not) is held on /dev/cpu_dma_latency for the whole run where
    permitted (``run.dma_latency`` says whether it was), as cyclictest does by default: it
    keeps idle CPUs out of deep idle states, for the daemons too, as
    ``realtime.cpu_dma_latency`` does on a vehicle PC (``DMA_LATENCY_DEFAULT``).
    ``profile`` runs every follower on that vehicle profile, each of its channels a bus.
    ``on_buses(interface, channels, names)`` is told the bench's buses once they are up
    and before any process starts (``cacc bench --monitor`` reads them), and the closer it
    returns is called before they go down; the CPU of this process, where it reads them,
    then counts in the bench's figure as ``monitor``."""
    profile = resolved_profile(profile)
    sc = with_profile(load_scenario(name), profile)
    out.mkdir(parents=True, exist_ok=True)
    (out / "logs").mkdir(exist_ok=True)
    t_wall = time.monotonic()
    layout = follower_buses(sc)
    chans = bring_up([b for bs in layout for b in bs], bus, out / "logs" if record else None)
    run = BenchRun(sc, out, chans.interface, [bs[0] for bs in layout], time_scale=time_scale,
                   buses=layout, profile=profile)
    scale = ["--time-scale", f"{time_scale:g}"] if time_scale != 1.0 else []
    env = dict(os.environ, PYTHONUNBUFFERED="1", **SINGLE_THREADED)
    env.pop("WATCHDOG_PID", None)
    # the relay records what it carries; on vcan and the remote servers a client does
    recorder = (Recorder(chans.interface, chans.channels, chans.names, out / "logs")
                if record and not chans.recorded else None)
    monitor = LoadMonitor(time_scale=time_scale).start()
    prio = _Priorities(monitor, priority == "auto")
    started = prio.started
    for i, p in enumerate(chans.servers):
        started("relay" if chans.interface == "cacc-relay" else f"server {i + 1}", p.pid)
    if recorder is not None or on_buses is not None:
        monitor.watch("recorder" if on_buses is None else "monitor", os.getpid())
    close_tap: Callable[[], None] | None = None
    hil: Proc | None = None
    qos = _hold_latency(run, dma_latency)
    try:
        if on_buses is not None:
            close_tap = on_buses(chans.interface, chans.channels, chans.names)
        # systemd's side of sd_notify, a process of its own as systemd is
        run.notify = NotifyRecorder(run.names, run.out / "logs" / "sd_notify.jsonl", env)
        started("sd_notify", run.notify.popen.pid)
        for proc in _start_daemons(run, chans, env, scale):
            assert proc.notify is not None
            started(proc.name, proc.popen.pid, proc.notify.ready)
        hil = _start_hil(run, chans, env, scale, hil_fifo)
        started("hil", hil.popen.pid, lambda: bool(run.hil_events))
        _follow_hil(run, hil, sc, progress, dict(actions or {}), prio.raise_running)
        run.fifo = prio.fifo()
    finally:
        try:
            if close_tap is not None:  # the monitor's readers, before their buses go
                close_tap()
        finally:
            try:
                _tear_down(run, hil, recorder, chans, monitor)
            finally:  # a request left open would hold the CPUs for this process's lifetime
                if qos is not None:
                    os.close(qos)
        run.wall_seconds = time.monotonic() - t_wall
    return run


def _start_daemons(run: BenchRun, chans: Channels, env: dict[str, str],
                   scale: list[str]) -> list[Proc]:
    """One ``caccd`` per follower on its channel, each talking sd_notify to ``run.notify``
    as it would to systemd; their output goes to ``logs/caccd-N.out``."""
    procs = []
    assert run.notify is not None
    for i, (f, n, where) in enumerate(zip(run.scenario.followers, run.names,
                                          _addresses(run, chans), strict=True)):
        log = run.out / "logs" / f"caccd-{n}.out"
        fh = open(log, "w", encoding="utf-8")  # noqa: SIM115 - lives as long as the process
        notify = run.notify.daemon(i)
        denv = dict(env, NOTIFY_SOCKET=notify.address,
                    WATCHDOG_USEC=str(round(WATCHDOG_USEC * run.time_scale)))
        logical = list(follower_profile(f.config).channels)
        channels = (["--channel", where[0]] if len(where) == 1 else
                    [a for lg, ch in zip(logical, where, strict=True)
                     for a in ("--bind", f"{lg}={ch}")])
        profile = ["--profile", run.profile] if run.profile else []
        daemon = subprocess.Popen(
            [sys.executable, "-m", "caccd.app", "--config", f.config.source,
             "--interface", chans.interface, *channels, *profile, *scale],
            stdout=fh, stderr=subprocess.STDOUT, text=True, env=denv)
        procs.append(Proc(f"caccd {n}", daemon, log, output=fh, notify=notify))
        run.procs.append(procs[-1])
    return procs


def _addresses(run: BenchRun, chans: Channels) -> list[list[str]]:
    """Each follower's buses as python-can's Bus(channel=...) takes them."""
    at = dict(zip(chans.names, chans.channels, strict=True))
    return [[at[b] for b in bs] for bs in run.buses]


def _start_hil(run: BenchRun, chans: Channels, env: dict[str, str], scale: list[str],
               hil_fifo: int | None) -> Proc:
    """The HIL process on every channel; its output is read line by line by the bench."""
    cmd = [sys.executable, "-m", "cacc.cli.main", "hil", "--scenario", run.scenario.source,
           "--interface", chans.interface, "--out", str(run.out), *scale]
    if run.profile:
        cmd += ["--profile", run.profile]
    for where in _addresses(run, chans):
        cmd += ["--channel", ",".join(where)]
    if hil_fifo is not None:
        cmd += ["--sched-fifo", str(hil_fifo)]
    hp = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          env=env)
    hil = Proc("hil", hp, run.out / "logs" / "hil.out")
    run.procs.append(hil)
    return hil


def _tear_down(run: BenchRun, hil: Proc | None, recorder: Recorder | None, chans: Channels,
               monitor: LoadMonitor) -> None:
    """Stop every process (the HIL last), the recorder, the buses and the monitor; keep
    what they leave in ``run``."""
    grace = STOP_GRACE * run.time_scale  # writing the HIL's results is slow there too
    _stop_all([p for p in run.procs if p is not hil], grace)
    if run.notify is not None:  # after the daemons: their STOPPING=1 is in its record
        run.notify.close()
    if hil is not None:
        _stop(hil, grace)
    run.logs = recorder.stop() if recorder is not None else []
    run.server_exit_codes = chans.close()
    run.logs = run.logs or chans.recorded
    run.relay_dropped = chans.dropped
    run.relay_realtime = chans.realtime
    run.load = monitor.stop()
    probe = monitor.probe
    run.freezes = probe.gaps if probe is not None and probe.fifo else None


def _hold_latency(run: BenchRun, us: int | None) -> int | None:
    """The PM QoS request for the run, its descriptor (None: not asked or refused)."""
    if us is None:
        return None
    try:
        fd = hold_dma_latency(us)
    except OSError as err:
        run.dma_latency_note = f"refused ({err.strerror or err})"
        return None
    run.dma_latency, run.dma_latency_note = us, "held"
    return fd


def _follow_hil(run: BenchRun, hil: Proc, sc: Scenario, progress: IO[str] | None,
                actions: dict[float, Action], poll: Callable[[], None]) -> None:
    """Read the HIL's event lines until the scenario is complete; raise if it fails.
    ``poll`` runs every POLL seconds meanwhile."""
    assert hil.popen.stdout is not None
    lines: list[str] = []
    done = threading.Event()

    def reader() -> None:
        assert hil.popen.stdout is not None
        with open(hil.log, "w", encoding="utf-8") as fh:
            for line in hil.popen.stdout:
                fh.write(line)
                lines.append(line.strip())
                if line.startswith(("event=complete", "event=error")):
                    done.set()
        done.set()

    threading.Thread(target=reader, daemon=True).start()
    # a slow machine is slow at starting processes too: the margin scales with the run
    deadline = time.monotonic() + (sc.hil.start_timeout + sc.duration + MARGIN) * run.time_scale
    seen = 0
    while not done.wait(POLL):
        run.hil_events = lines
        poll()
        for line in lines[seen:]:
            if isinstance(ev := read_event(line), Progress):
                t = float(ev.t)
                if progress is not None:
                    _progress(t, sc.duration, progress)
                for when in sorted(w for w in actions if w <= t):
                    actions.pop(when)(run)
            elif (mono0 := started_mono(line)) is not None:
                _start_process_faults(run, mono0)
                if progress is not None:
                    progress.write(f"  all {len(sc.followers)} daemons in STANDBY: running "
                                   f"{sc.name} for {sc.duration:g} s\n")
        seen = len(lines)
        if time.monotonic() > deadline:
            raise BenchError(f"{sc.name}: the HIL did not finish in time (see {hil.log})")
        if hil.popen.poll() is not None:
            break
    run.hil_events = list(lines)
    if progress is not None:
        _progress(sc.duration, sc.duration, progress)
        progress.write("\n")
    if not any(x.startswith("event=complete") for x in lines):
        why = next((x for x in lines if x.startswith("event=error")), "the HIL exited early")
        raise BenchError(f"{sc.name}: {why} (see {hil.log} and logs/caccd-*.out)")


SIGNALS = {"sigstop": signal.SIGSTOP, "sigkill": signal.SIGKILL, "sigterm": signal.SIGTERM}


def _start_process_faults(run: BenchRun, t0_mono: float) -> None:
    """Signal the daemons as the scenario's process faults say, on the scenario clock (the
    HIL's start on CLOCK_MONOTONIC), from a thread: the event loop above only polls every
    0.2 s. The HIL stamps the reactions on that clock too; a wall-clock schedule would
    carry the error of the wall stamp's pairing with it, and any step of the wall clock,
    into every detection time."""
    faults = sorted((f for f in run.scenario.faults if f.kind in SIGNALS),
                    key=lambda f: f.start)
    if not faults:
        return
    k = run.time_scale

    def at(t: float) -> None:
        time.sleep(max(0.0, t0_mono + t * k - time.monotonic()))

    def apply() -> None:
        for f in faults:
            at(f.start)
            p = run.daemon(f.vehicle).popen
            if p.poll() is not None:
                continue
            sent = time.monotonic()
            p.send_signal(SIGNALS[f.kind])
            run.process_faults.append({"kind": f.kind, "vehicle": f.vehicle,
                                       "t": round((sent - t0_mono) / k, 4)})
            if f.kind == "sigstop":
                at(f.end)
                p.send_signal(signal.SIGCONT)
                run.process_faults.append({"kind": "sigcont", "vehicle": f.vehicle,
                                           "t": round((time.monotonic() - t0_mono) / k,
                                                      4)})

    threading.Thread(target=apply, daemon=True, name="process-faults").start()
