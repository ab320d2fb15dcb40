"""Reading a bench run: the daemons' logs (parsed once), the recordings' frames and stamps,
the trajectories the HIL wrote, and the run's clock map."""

from __future__ import annotations

import functools
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from cacc.contract import Codec
from cacc.sim import SimResult
from cacc_hil.platform.clockmap import ClockMap
from cacc_hil.report.tables import DaemonLog, DaemonMode, OverrunAt
from cacc_hil.run import BenchRun
from caccd import events
from caccd.logs import parse


def load_bench(run: BenchRun) -> SimResult:
    d = np.load(run.out / "hil_trajectories.npz")
    return SimResult(run.scenario, "bench", d["t"], d["x"], d["v"], d["a"], d["u"], d["s"], ())


def daemon_events(path: Path) -> Iterator[tuple[str, events.Event | None]]:
    """Each line of a daemon's log with its typed event (``caccd.events``; None: an event
    without a type), the schema checked at its ``running`` line."""
    for n, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines()):
        ev = events.read(line, f"{path}:{n + 1}")
        if isinstance(ev, events.Running):
            events.check_schema(ev, f"{path}:{n + 1}")
        yield line, ev


def daemon_log(path: Path) -> DaemonLog:
    summaries: list[events.TickSummary] = []
    modes: list[DaemonMode] = []
    errors: list[str] = []
    overruns: list[OverrunAt] = []
    locked: str | None = None  # its lock_memory result (caccd.rt.lock_memory)
    for line, ev in daemon_events(path):
        if isinstance(ev, events.TickSummary):
            summaries.append(ev)
        elif isinstance(ev, events.ModeChanged):
            modes.append(DaemonMode(ev.tick, ev.previous, ev.mode, ev.reason, ev.code.value,
                                    ev.wall, ev.due_mono))
        elif isinstance(ev, events.Realtime) and ev.setting == "lock_memory":
            locked = ev.result
        elif isinstance(ev, events.Overrun):
            overruns.append(OverrunAt(ev.wall, ev.missed))
        elif parse(line).get("level") in ("ERROR", "CRITICAL"):
            errors.append(line)
    last = summaries[-1] if summaries else None
    return DaemonLog(
        # each summary line covers its own window of ticks
        late_p50_ms=float(np.median([s.late_p50_ms for s in summaries])) if summaries else None,
        late_p99_ms=max((s.late_p99_ms for s in summaries), default=None),
        late_max_ms=max((s.late_max_ms for s in summaries), default=None),
        compute_p99_ms=max((s.compute_p99_ms for s in summaries), default=None),
        overruns=last.overruns if last else None,
        longest_stall=last.longest_stall if last else None,
        sent=last.sent if last else None,
        send_failures=last.send_failures if last else None,
        v2v_filled=last.v2v_filled if last else None,
        mode_changes=modes, overruns_at=overruns, errors=errors, lock_memory=locked)


CAN_ERR_FLAG, CAN_ERR_BUSERROR = 0x20000000, 0x80  # linux/can.h, as python-can reads them


def capture_index(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Each frame's arbitration id and timestamp in a ``candump -L`` capture, in file order,
    as ``can.LogReader`` reads them (an error frame has id 0). The report reads only these,
    and python-can's reader, which parses every payload byte by byte, took 85 % of a paper-5
    report (a second per pass over four captures here, half a minute in the test VM); one
    pass per capture file, kept while the file is unchanged."""
    st = path.stat()
    return _capture_index(str(path), st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=16)
def _capture_index(path: str, _mtime_ns: int, _size: int) -> tuple[np.ndarray, np.ndarray]:
    ids, stamps = [], []
    with open(path, encoding="ascii", errors="replace") as f:
        for line in f:
            parts = line.split()
            if not parts:
                continue
            can_id = int(parts[2].split("#", 1)[0], 16)
            error = can_id & CAN_ERR_FLAG and can_id & CAN_ERR_BUSERROR
            ids.append(0 if error else can_id & 0x1FFFFFFF)
            stamps.append(float(parts[0][1:-1]))
    return np.array(ids, dtype=np.int64), np.array(stamps)


def channel_frames(path: Path, codec: Codec | Callable[[int], str | None]) -> dict[str, int]:
    """How many frames of each name the recording holds (unknown ones by hex ID); names
    by our contract, or by ``codec`` as a function (a vehicle profile's names)."""
    name_of = codec.name_of if isinstance(codec, Codec) else codec
    ids, _stamps = capture_index(path)
    found, n = np.unique(ids, return_counts=True)
    counts: Counter[str] = Counter()
    for fid, c in zip(found.tolist(), n.tolist(), strict=True):
        counts[name_of(fid) or hex(fid)] += c
    return dict(sorted(counts.items()))


def clock_map(run: BenchRun) -> ClockMap | None:
    """The run's scenario time against the wall clock of its stamps; None if it never
    started."""
    return ClockMap.of(run.hil_events, run.time_scale)


def started_wall(run: BenchRun) -> float | None:
    cm = clock_map(run)
    return None if cm is None else cm.t0
