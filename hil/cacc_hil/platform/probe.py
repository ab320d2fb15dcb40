"""The freeze probe's process: one thread per CPU, pinned to it, that only sleeps, under
SCHED_FIFO above everything the bench runs.

A virtual CPU can stop on its own (the host runs something else on it) while the other
keeps going: a single probe on the running CPU would see nothing while a daemon on the
stopped one misses its tick. So every CPU gets its own probe. When a probe did not run for
``gap`` seconds, that CPU ran nothing of ours: only the kernel or the host can stop a
SCHED_FIFO thread at the top priority, no program (the bench's included) can.

It runs in its own process so that no other Python thread of the bench can hold the GIL it
needs. ``python -m cacc_hil.platform.probe PERIOD GAP PRIORITY``: prints ``ready fifo=0|1``, probes
until its standard input closes, then prints one ``cpu start end`` line (wall times) per gap.
"""

from __future__ import annotations

import os
import sys
import threading
import time


def _probe(cpu: int, period: float, gap: float, priority: int, done: threading.Event,
           gaps: list[tuple[int, float, float]], fifo: list[bool]) -> None:
    try:
        os.sched_setaffinity(0, {cpu})  # 0: this thread
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        fifo.append(True)
    except OSError:
        fifo.append(False)
    last = time.monotonic()
    while not done.is_set():
        time.sleep(period)
        now = time.monotonic()
        if now - last > gap:
            wall = time.time()
            gaps.append((cpu, wall - (now - last), wall))
        last = now


def main(argv: list[str] | None = None) -> int:
    period, gap, priority = argv or sys.argv[1:]
    done = threading.Event()
    gaps: list[tuple[int, float, float]] = []
    fifo: list[bool] = []
    cpus = sorted(os.sched_getaffinity(0))
    threads = [threading.Thread(target=_probe, args=(c, float(period), float(gap),
                                                     int(priority), done, gaps, fifo),
                                daemon=True) for c in cpus]
    for t in threads:
        t.start()
    while len(fifo) < len(cpus):
        time.sleep(0.001)
    print(f"ready fifo={int(all(fifo))}", flush=True)
    sys.stdin.read()  # until the bench closes it
    done.set()
    for t in threads:
        t.join(1.0)
    for cpu, a, b in sorted(gaps, key=lambda g: g[1]):
        print(f"{cpu} {a:.6f} {b:.6f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
