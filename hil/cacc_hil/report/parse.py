"""Reading a bench run: the daemons' logs (parsed once), the recordings' frames and stamps,
the trajectories the HIL wrote, and the run's clock map."""

from __future__ import annotations

import functools
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from cacc.contract import Codec
from cacc.sim import SimResult
from cacc_hil.platform.clockmap import ClockMap
from cacc_hil.run import BenchRun
from caccd.logs import parse


def load_bench(run: BenchRun) -> SimResult:
    d = np.load(run.out / "hil_trajectories.npz")
    return SimResult(run.scenario, "bench", d["t"], d["x"], d["v"], d["a"], d["u"], d["s"], ())


def daemon_log(path: Path) -> dict[str, Any]:
    summaries, modes, errors, overruns = [], [], [], []
    locked: str | None = None  # its lock_memory result (caccd.rt.lock_memory)
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        kv = parse(line)
        ev = kv.get("event")
        if ev == "summary":
            summaries.append(kv)
        elif ev == "mode":
            modes.append({"tick": int(kv["tick"]), "from": kv["previous"], "to": kv["mode"],
                          "reason": kv.get("reason", ""), "code": kv.get("code"),
                          "wall": float(kv["wall"]) if "wall" in kv else None,
                          "due_mono": float(kv["due_mono"]) if "due_mono" in kv else None})
        elif ev == "realtime" and kv.get("setting") == "lock_memory":
            locked = kv.get("result")
        elif ev == "overrun" and "wall" in kv:
            overruns.append({"wall": float(kv["wall"]), "missed": int(kv["missed"])})
        elif kv.get("level") in ("ERROR", "CRITICAL"):
            errors.append(line)

    def col(key: str) -> list[float]:
        return [float(s[key]) for s in summaries if key in s]

    last = summaries[-1] if summaries else {}
    return {
        # each summary line covers its own window of ticks
        "late_p50_ms": float(np.median(col("late_p50_ms"))) if col("late_p50_ms") else None,
        "late_p99_ms": max(col("late_p99_ms"), default=None),
        "late_max_ms": max(col("late_max_ms"), default=None),
        "compute_p99_ms": max(col("compute_p99_ms"), default=None),
        "overruns": int(last.get("overruns", 0)) if last else None,
        "longest_stall": int(last.get("longest_stall", 0)) if last else None,
        "sent": int(last.get("sent", 0)) if last else None,
        "send_failures": int(last.get("send_failures", 0)) if last else None,
        "v2v_filled": int(last.get("v2v_filled", 0)) if last else None,
        "mode_changes": modes,
        "overruns_at": overruns,
        "errors": errors,
        "lock_memory": locked,
    }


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


def channel_frames(path: Path, codec: Codec) -> dict[str, int]:
    ids, _stamps = capture_index(path)
    found, n = np.unique(ids, return_counts=True)
    counts: Counter[str] = Counter()
    for fid, c in zip(found.tolist(), n.tolist(), strict=True):
        counts[codec.name_of(fid) or hex(fid)] += c
    return dict(sorted(counts.items()))


def clock_map(run: BenchRun) -> ClockMap | None:
    """The run's scenario time against the wall clock of its stamps; None if it never
    started."""
    return ClockMap.of(run.hil_events, run.time_scale)


def started_wall(run: BenchRun) -> float | None:
    cm = clock_map(run)
    return None if cm is None else cm.t0
