"""What the machine was doing during a bench run: CPU per process, CPU pressure, steal.

A sampler thread reads ``/proc/stat`` (idle and stolen CPU time of the machine),
``/proc/pressure/cpu`` (how long some task waited for a CPU: the run queue, where the kernel
has PSI) and ``/proc/PID/stat`` of every bench process, every ``PERIOD``. The report uses
it to name why a daemon's input went missing: the bench itself keeping the CPUs busy (a
bench failure), another program doing so, or the machine not running anything at all (a
frozen virtual CPU: the only case the bench cannot cause).
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

PERIOD = 0.05  # s of scenario time between samples (wall: times the bench's time scale)
# s of scenario time before and after a slip that the load around it is read over
WINDOW_BEFORE, WINDOW_AFTER = 0.2, 0.1
TICK = os.sysconf("SC_CLK_TCK")
CPUS = os.cpu_count() or 1
PSI = Path("/proc/pressure/cpu")

# A frozen virtual CPU runs nothing: the window around the slip shows little CPU time. At
# least a whole core's worth of work on two CPUs (half of them busy), or tasks queueing for a
# CPU, means something was running instead of the late process: an overload.
OVERLOAD_BUSY = 0.5  # fraction of all CPUs busy
OVERLOAD_PRESSURE = 0.2  # fraction of the time some runnable task waited for a CPU
BENCH_SHARE = 0.5  # of the busy CPU time: above it, the bench starved itself
# The host can take the CPUs in slices shorter than the probe's gap: no probe sees a stop,
# yet a process waits for its CPU slice after slice (a window a tenth busy, a quarter of the
# CPUs stolen, an HIL slot tens of ms late). The bench cannot starve itself on CPUs it
# leaves idle, so where the host took a tenth of the CPUs or more, and more CPU time than
# the bench used, while the machine's own work (busy less steal, at least the bench's)
# stayed under OVERLOAD_BUSY, the host took it
HOST_STEAL = 0.1  # fraction of all CPUs stolen by the hypervisor


@dataclass(frozen=True)
class MachineSample:
    wall: float  # time.time()
    idle: float  # s of CPU time (all CPUs) idle since boot
    steal: float  # s stolen by the hypervisor
    waiting: float | None  # s some task waited for a CPU (PSI "some"), None without PSI
    procs: dict[str, float]  # name -> CPU s used by that process since it started
    # name -> page faults of that process that read from disk (major faults) since it started
    faults: dict[str, int] = field(default_factory=dict)


def stolen_seconds() -> float:
    """CPU s the hypervisor stole since boot, all CPUs."""
    return _machine()[1]


def _machine() -> tuple[float, float]:
    """(idle, stolen) CPU s since boot, all CPUs. Busy time is what is not idle: the busy
    counters of /proc/stat are sampled at the timer tick and miss a bench's short wake-ups,
    while a tickless kernel accounts idle time exactly."""
    with open("/proc/stat", encoding="ascii") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    # user nice system idle iowait irq softirq steal guest guest_nice
    return (v[3] + v[4]) / TICK, (v[7] if len(v) > 7 else 0) / TICK


def _waiting() -> float | None:
    try:
        line = PSI.read_text(encoding="ascii").split("\n", 1)[0]
    except OSError:
        return None
    return int(line.rsplit("total=", 1)[1]) / 1e6


def process_cpu(pid: int) -> float | None:
    """utime + stime of a process in s; None once it is gone."""
    stat = process_stat(pid)
    return None if stat is None else stat[0]


def process_stat(pid: int) -> tuple[float, int] | None:
    """(utime + stime in s, major page faults) of a process; None once it is gone."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except OSError:
        return None
    # proc(5): majflt is field 12, utime 14, stime 15; the split starts at field 3
    return (int(fields[11]) + int(fields[12])) / TICK, int(fields[9])


PROBE_PERIOD = 0.002  # s each CPU's probe sleeps
# s: a longer gap between a probe's wake-ups is a freeze of its CPU. A daemon misses a tick
# only if it cannot run for a whole tick (10 ms); a top-priority thread here wakes within
# 0.2 ms of its time, so 6 ms past it is no scheduling jitter
PROBE_GAP = 0.008
PROBE_FIFO = 50  # above the bench's own processes: only the kernel or the host can stop it
PROBE_START = 5.0  # s the probe's process may take to start


class FreezeProbe:
    """Where the machine stopped: ``cacc_hil.platform.probe`` in a process of its own, a SCHED_FIFO
    thread per CPU that only sleeps. If even one of them did not run for PROBE_GAP, its CPU
    ran nothing (a frozen virtual CPU, or the kernel): no program, the bench's included,
    could have caused that."""

    def __init__(self, time_scale: float = 1.0) -> None:
        # a bench run K times slower (an emulated machine) probes K times less often: its
        # daemons miss a tick only after K ticks' worth of wall time, and every wake-up of
        # a top-priority thread costs an emulated CPU dearly
        self.period, self.gap = PROBE_PERIOD * time_scale, PROBE_GAP * time_scale
        self.gaps: list[tuple[float, float]] = []  # wall times (start, end), any CPU
        self.fifo = False
        self._proc: subprocess.Popen[str] | None = None

    def start(self) -> FreezeProbe:
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "cacc_hil.platform.probe", f"{self.period}", f"{self.gap}",
             f"{PROBE_FIFO}"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        assert self._proc.stdout is not None
        ready = self._proc.stdout.readline().split()
        self.fifo = ready == ["ready", "fifo=1"]
        return self

    def stop(self) -> None:
        if self._proc is None:
            return
        try:
            out, _ = self._proc.communicate("", timeout=PROBE_START)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            out, _ = self._proc.communicate()
        self._proc = None
        for line in out.splitlines():
            _cpu, a, b = line.split()
            self.gaps.append((float(a), float(b)))

    def froze(self, t0: float, t1: float) -> bool:
        """Whether the machine stopped somewhere in wall times t0 .. t1."""
        return self.fifo and stopped(self.gaps, t0, t1)


def stopped(gaps: list[tuple[float, float]], t0: float, t1: float) -> bool:
    """Whether one of the probe's ``gaps`` overlaps wall times t0 .. t1."""
    return any(a <= t1 and b >= t0 for a, b in gaps)


@dataclass
class LoadMonitor:
    period: float = PERIOD  # scenario seconds
    samples: list[MachineSample] = field(default_factory=list)
    pids: dict[str, int] = field(default_factory=dict)
    # the bench's (see FreezeProbe): a machine too slow for real time is sampled as often in
    # scenario time, not K times as often, which would cost it the CPU it lacks
    time_scale: float = 1.0
    probe: FreezeProbe | None = None
    _done: threading.Event = field(default_factory=threading.Event)
    _thread: threading.Thread | None = None

    def watch(self, name: str, pid: int) -> None:
        self.pids[name] = pid

    def start(self) -> LoadMonitor:
        self._thread = threading.Thread(target=self._run, daemon=True, name="load-monitor")
        self._thread.start()
        if self.probe is None:
            self.probe = FreezeProbe(self.time_scale)
        self.probe.start()
        return self

    def _run(self) -> None:
        last: dict[str, float] = {}
        faults: dict[str, int] = {}
        while not self._done.is_set():
            idle, steal = _machine()
            for name, pid in list(self.pids.items()):
                stat = process_stat(pid)
                if stat is not None:
                    last[name], faults[name] = stat
            self.samples.append(MachineSample(time.time(), idle, steal, _waiting(), dict(last),
                                       dict(faults)))
            self._done.wait(self.period * self.time_scale)

    def stop(self) -> list[MachineSample]:
        self._done.set()
        if self.probe is not None:
            self.probe.stop()
        if self._thread is not None:
            self._thread.join(1.0)
        return self.samples


@dataclass(frozen=True)
class Window:
    """The machine between two samples, as fractions of the elapsed time."""

    seconds: float
    busy: float  # of all CPUs
    steal: float  # of all CPUs
    pressure: float | None
    bench: float  # CPU the bench's processes used, in cores
    faults: int = 0  # page faults of the bench's processes that read from disk

    @property
    def overloaded(self) -> bool:
        return self.busy >= OVERLOAD_BUSY or (self.pressure or 0.0) >= OVERLOAD_PRESSURE

    @property
    def own(self) -> float:
        """The share of all CPUs this machine's own programs kept busy: busy, less what the
        host stole."""
        return max(self.busy - self.steal, 0.0)

    @property
    def stolen(self) -> bool:
        """Whether the host, not a program here, took the CPUs (HOST_STEAL). "busy" is all
        time not idle, steal included, but a tickless kernel can count a stolen wake-up as
        idle (busy 0.11 beside steal 0.25): the bench's own cores bound the work from
        below."""
        own = max(self.own, self.bench / CPUS)
        return (self.steal >= HOST_STEAL and self.steal * CPUS >= self.bench
                and own < OVERLOAD_BUSY)


def window(samples: list[MachineSample], t0: float, t1: float) -> Window | None:
    """The load between the samples around wall times t0 .. t1; None without two."""
    inside = [s for s in samples if t0 <= s.wall <= t1]
    before = [s for s in samples if s.wall < t0][-1:]
    after = [s for s in samples if s.wall > t1][:1]
    span = before + inside + after
    if len(span) < 2:
        return None
    a, b = span[0], span[-1]
    dt = b.wall - a.wall
    if dt <= 0:
        return None
    bench = sum(b.procs.get(n, 0.0) - a.procs.get(n, b.procs.get(n, 0.0)) for n in b.procs)
    pressure = (b.waiting - a.waiting) / dt if a.waiting is not None and \
        b.waiting is not None else None
    busy = 1.0 - (b.idle - a.idle) / dt / CPUS
    faults = sum(n - a.faults.get(p, n) for p, n in b.faults.items())
    return Window(dt, min(max(busy, 0.0), 1.0), (b.steal - a.steal) / dt / CPUS, pressure,
                  bench / dt, faults)


def own_busy_share(seconds: float) -> float:
    """``Window.own`` over the next ``seconds``: about 1/CPUS for one process that spins."""
    def now() -> MachineSample:
        idle, steal = _machine()
        return MachineSample(time.time(), idle, steal, None, {})

    first = now()
    time.sleep(seconds)
    last = now()
    w = window([first, last], first.wall, last.wall)
    return w.own if w is not None else 0.0


FROZE = "machine froze"  # nothing ran (the probe saw a CPU stop)
STOLEN = "host took the CPUs"  # the hypervisor ran something else (Window.stolen)
BENCH = "bench overload"  # the bench's own processes kept the CPUs busy
OTHER = "other load"  # something else did
PLATFORM = frozenset({FROZE, STOLEN})  # the causes the bench cannot make: platform stalls
# what a platform stall's cause says of the machine, and how the bench knows it
STALLED = {FROZE: ("the machine froze", "the freeze probe saw a CPU stop"),
           STOLEN: ("the host took the CPUs", "it stole more CPU time than the bench used")}


def cause(samples: list[MachineSample], t_wall: float,
          gaps: list[tuple[float, float]] | None = None, before: float = WINDOW_BEFORE,
          after: float = WINDOW_AFTER) -> tuple[str, Window | None]:
    """Why the bench missed a deadline around wall time ``t_wall`` (the load from ``before``
    to ``after`` wall seconds around it).

    With the freeze probe's ``gaps`` (it ran under SCHED_FIFO), the machine froze exactly
    when the probe saw it stop; otherwise the host took the CPUs where the window says so
    (``Window.stolen``), and anything else is load, the bench's or another program's.
    Without them, a slip while the CPUs were not overloaded is put down to a freeze."""
    w = window(samples, t_wall - before, t_wall + after)
    if gaps is not None:
        if stopped(gaps, t_wall - before, t_wall + after):
            return FROZE, w
    elif w is None or not w.overloaded:
        return FROZE, w
    if w is None:
        return OTHER, w
    if w.stolen:
        return STOLEN, w
    return (BENCH if w.bench >= BENCH_SHARE * w.busy * CPUS else OTHER), w


def _nearest(samples: list[MachineSample], t0: float,
             t1: float) -> tuple[MachineSample, MachineSample]:
    """The samples nearest wall times t0 and t1."""
    return (min(samples, key=lambda s: abs(s.wall - t0)),
            min(samples, key=lambda s: abs(s.wall - t1)))


def major_faults(samples: list[MachineSample], t0: float, t1: float) -> dict[str, int]:
    """Page faults read from disk by each process between wall times t0 and t1 (the
    nearest samples), for the processes that took any."""
    if not samples:
        return {}
    a, b = _nearest(samples, t0, t1)
    out = {n: k - a.faults.get(n, 0) for n, k in b.faults.items()}
    return {n: k for n, k in out.items() if k}


def cpu_seconds(samples: list[MachineSample], t0: float, t1: float) -> dict[str, float]:
    """CPU s each process used between wall times t0 and t1 (the nearest samples)."""
    if not samples:
        return {}
    a, b = _nearest(samples, t0, t1)
    return {n: round(b.procs[n] - a.procs.get(n, 0.0), 3) for n in b.procs}
