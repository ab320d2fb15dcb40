"""The bench's own cost and margin: paper-5 on the relay and on per-channel servers, and
paper-5 again and again beside one busy process.

    python bench/headroom.py [--busy-runs 10] [--json FILE]

For each bus (the relay on its Unix socket, the relay over TCP on 127.0.0.1 as it was
before, then python-can-remote servers, the earlier bus) one paper-5 run
on an idle machine: the CPU every process of the bench used while the scenario ran (from
/proc, by the bench's load monitor), in cores, and the HIL's publication slots sent more
than 1 ms late. Then ``--busy-runs`` runs on the relay with one process spinning beside
them: a run is valid when the bench neither starved its daemons nor was starved (no
overload), no daemon missed a tick during the scenario and every acceptance check passed.
A run that the machine itself spoiled (the freeze probe saw it stop, as a platform stall
or inside a missed tick, every missed tick fell inside a stop, no overload) is made again,
``--extra-runs`` times at most in all, and shown apart, as ``bench/scale.py`` does; the
HIL's lateness beside the busy process is counted over every run, the repeated ones too.

Every run holds /dev/cpu_dma_latency at 0, as ``cacc bench`` does by default; one more
idle run on the relay leaves the idle states alone (``cacc bench --cpu-dma-latency off``),
for comparison. Beside the idle runs, the floor under the HIL's
lateness in the same hour: a lone process under SCHED_FIFO at the bench's priority, woken
by a timerfd at the HIL's slot rate (100 Hz) and doing nothing else; what share of its
wake-ups came more than 1 ms late, without the hold and with it; and once more with the
hold, beside the busy process, before the busy runs.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing as mp
import os
import platform
import select
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from result_records import HeadroomResult, HeadroomRun, WakeFloor

from cacc import records
from cacc_hil.hil_timing import LATE  # a slot later than this counts as late
from cacc_hil.platform import settle
from cacc_hil.platform.retry import machine_spoiled, until_valid
from cacc_hil.report import acceptance
from cacc_hil.report.judge import build_report
from cacc_hil.report.tables import LoadSummary
from cacc_hil.run import BENCH_FIFO, DMA_LATENCY_DEFAULT, run_bench
from caccd.rt import try_hold_dma_latency
from caccd.ticker import TimerFd, next_boundary

SLOT = 0.01  # s, the HIL's publication slot in paper-5 (the DBC's 10 ms sensor cycles)
# bounded, in case this process dies without killing it: longer than 15 busy runs take
SPIN = "import time\nend = time.monotonic() + 1800\nwhile time.monotonic() < end:\n    pass\n"


def one_run(bus: str, out: Path,
            dma_latency: int | None = DMA_LATENCY_DEFAULT) -> HeadroomRun:
    run = run_bench("paper-5", out, progress=None, bus=bus, dma_latency=dma_latency)
    r = build_report(run, plot=False)
    hd, ld = r.hil.deadline, r.load
    problems = acceptance.check(run, r)
    if ld is None:  # the HIL never started: nothing was sampled
        ld = LoadSummary(0.0, {}, 0.0, None, None, None, {})
    return HeadroomRun(
        bus=bus, sched_fifo=r.sched_fifo, cpu_dma_latency=r.cpu_dma_latency,
        cpu_dma_latency_note=r.cpu_dma_latency_note,
        bench_cores=ld.bench_cores, cpu_seconds=ld.cpu_seconds,
        machine_busy=ld.machine_busy, steal=ld.steal,
        hil_late_slots=hd.late_slots, hil_slots=hd.slots,
        hil_late_percent=100.0 * hd.late_fraction, hil_late_in_freezes=hd.late_in_freezes,
        missed_ticks=sum(d.missed_in_scenario for d in r.daemons.values()),
        missed_ticks_frozen=sum(d.missed_in_scenario - d.missed_unexplained
                                for d in r.daemons.values()),
        machine_froze=bool(r.platform_stalls), overloads=len(r.overloads),
        problems=problems, valid=not problems and not r.platform_stalls)


def spoiled(run: HeadroomRun) -> bool:
    """A run the machine spoiled (``cacc_hil.platform.retry.machine_spoiled``): run again."""
    return machine_spoiled(run.machine_froze, run.overloads, run.missed_ticks,
                           run.missed_ticks_frozen)


def busy_runs(count: int, extra: int, out: Path) -> tuple[list[HeadroomRun],
                                                          list[HeadroomRun]]:
    """``count`` paper-5 runs on the relay (the caller keeps the busy process running),
    each run again while the machine spoiled it, ``extra`` repeats in all at most: the
    runs that count, and the discarded ones."""
    counted: list[HeadroomRun] = []
    discarded: list[HeadroomRun] = []
    for i in range(count):
        def attempt(k: int, i: int = i) -> HeadroomRun:
            got = one_run("relay", out / f"busy-{i}-{k}")
            print(said(got), flush=True)
            return got

        run, gone = until_valid(attempt, lambda r: not spoiled(r),
                                1 + extra - len(discarded), settle=settle.before_repeat(sys.stderr))
        counted.append(run)
        discarded += gone
    return counted, discarded


def said(record: Any) -> str:
    """A run or floor as one JSON line on stdout, while the benchmark goes on."""
    return json.dumps(dataclasses.asdict(record))


def _lone_loop(seconds: float, dma_latency: int | None, q: Any) -> None:
    fifo = True
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(BENCH_FIFO))
    except OSError:
        fifo = False
    # as the bench holds it (closed when this process ends)
    held = dma_latency if try_hold_dma_latency(dma_latency) is not None else None
    timer = TimerFd()
    timer.arm(next_boundary(SLOT) + SLOT, SLOT)
    poll = select.epoll()
    poll.register(timer.fileno(), select.EPOLLIN)
    k, late, wakes = -1, 0, 0
    while wakes < round(seconds / SLOT):
        poll.poll()
        passed = timer.read()
        if passed:
            woke = time.monotonic()
            k += passed
            wakes += 1
            late += woke - (timer.start + k * SLOT) > LATE
    q.put(WakeFloor(wakes, late, fifo, held))


def wake_floor(seconds: float, dma_latency: int | None = None) -> WakeFloor:
    """Wake-ups of a lone do-nothing SCHED_FIFO timerfd loop that came > 1 ms late, with
    ``dma_latency`` held on /dev/cpu_dma_latency as the bench can (None: without)."""
    q: Any = mp.get_context("fork").Queue()
    child = mp.get_context("fork").Process(target=_lone_loop, args=(seconds, dma_latency, q))
    child.start()
    try:
        floor: WakeFloor = q.get(timeout=seconds + 30)
    finally:
        child.join(5)
        if child.is_alive():
            child.kill()
    return floor


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--busy-runs", type=int, default=10)
    ap.add_argument("--extra-runs", type=int, default=5,
                    help="busy runs made again at most, in all, when the machine froze")
    ap.add_argument("--json")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        idle = []
        for bus in ("relay", "relay-tcp", "remote"):
            idle.append(one_run(bus, Path(tmp) / f"idle-{bus}"))
            print(said(idle[-1]), flush=True)
        # beside it: the same idle run without the hold (--cpu-dma-latency off)
        unheld = one_run("relay", Path(tmp) / "idle-unheld", None)
        print(said(unheld), flush=True)
        floor, floor_held = wake_floor(30.0), wake_floor(30.0, 0)
        print(said(floor), said(floor_held), sep="\n", flush=True)
        spin = subprocess.Popen([sys.executable, "-c", SPIN])
        try:
            # the same floor beside the busy process, held as the busy runs hold it: what
            # the machine leaves a woken SCHED_FIFO process there before the bench runs
            floor_busy = wake_floor(30.0, DMA_LATENCY_DEFAULT)
            print(said(floor_busy), flush=True)
            busy, discarded = busy_runs(args.busy_runs, args.extra_runs, Path(tmp))
        finally:
            spin.kill()
            spin.wait()
    result = HeadroomResult(platform.platform(), idle, unheld, floor, floor_held, floor_busy,
                            busy, discarded)
    for r in result.idle:
        print(f"{r.bus:>9}: bench {r.bench_cores:.2f} cores, HIL slots late > 1 ms "
              f"{r.hil_late_slots} of {r.hil_slots}, missed ticks {r.missed_ticks}")
    print(f"beside a busy process: {result.busy_valid} of {len(busy)} runs "
          f"valid ({result.busy_froze} with a platform stall), "
          f"{result.busy_missed_ticks} missed ticks "
          f"({result.busy_missed_ticks_frozen} in a platform stall); "
          f"{len(discarded)} more run(s) made again, the machine stalled in them")
    if args.json:
        records.write(result, Path(args.json))

if __name__ == "__main__":
    main()
