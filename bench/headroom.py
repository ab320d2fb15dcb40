"""The bench's own cost and margin: paper-5 on the relay and on per-channel servers, and
paper-5 again and again beside one busy process.

    python bench/headroom.py [--busy-runs 10] [--json FILE]

For each bus (the relay, then python-can-remote servers, the earlier bus) one paper-5 run
on an idle machine: the CPU every process of the bench used while the scenario ran (from
/proc, by the bench's load monitor), in cores, and the HIL's publication slots sent more
than 1 ms late. Then ``--busy-runs`` runs on the relay with one process spinning beside
them: a run is valid when the bench neither starved its daemons nor was starved (no
overload), no daemon missed a tick during the scenario and every acceptance check passed.
Runs in which the machine itself froze (the freeze probe) are counted apart.

Beside the idle runs, the floor under the HIL's lateness in the same hour: a lone process
under SCHED_FIFO at the bench's priority, woken by a timerfd at the HIL's slot rate (100 Hz)
and doing nothing else; what share of its wake-ups came more than 1 ms late.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import select
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from cacc_hil import acceptance
from cacc_hil.bench import BENCH_FIFO, run_bench
from cacc_hil.hil import LATE  # a slot later than this counts as late
from cacc_hil.report import build_report
from caccd.ticker import TimerFd, next_boundary

SLOT = 0.01  # s, the HIL's publication slot in paper-5 (the DBC's 10 ms sensor cycles)
SPIN = "import time\nend = time.monotonic() + 600\nwhile time.monotonic() < end:\n    pass\n"


def one_run(bus: str, out: Path) -> dict[str, Any]:
    run = run_bench("paper-5", out, progress=None, bus=bus)
    r = build_report(run, plot=False)
    hd = r.hil["deadline"]
    problems = acceptance.check(run, r)
    return {
        "bus": bus, "sched_fifo": r.sched_fifo,
        "bench_cores": r.load["bench_cores"], "cpu_seconds": r.load["cpu_seconds"],
        "machine_busy": r.load["machine_busy"],
        "hil_late_slots": hd["late_slots"], "hil_slots": hd["slots"],
        "hil_late_percent": 100.0 * hd["late_fraction"],
        "missed_ticks": sum(d["missed_in_scenario"] for d in r.daemons.values()),
        # of them, ticks missed while a CPU ran nothing (the freeze probe saw it stop)
        "missed_ticks_frozen": sum(d["missed_in_scenario"] - d["missed_unexplained"]
                                   for d in r.daemons.values()),
        "machine_froze": bool(r.platform_stalls),
        "overloads": len(r.overloads),
        "problems": problems,
        "valid": not problems and not r.platform_stalls,
    }


def _lone_loop(seconds: float, q: Any) -> None:
    fifo = True
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(BENCH_FIFO))
    except OSError:
        fifo = False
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
    q.put({"wakes": wakes, "late": late, "sched_fifo": fifo})


def wake_floor(seconds: float) -> dict[str, Any]:
    """Wake-ups of a lone do-nothing SCHED_FIFO timerfd loop that came > 1 ms late."""
    q: Any = mp.get_context("fork").Queue()
    child = mp.get_context("fork").Process(target=_lone_loop, args=(seconds, q))
    child.start()
    try:
        out: dict[str, Any] = q.get(timeout=seconds + 30)
    finally:
        child.join(5)
        if child.is_alive():
            child.kill()
    return {**out, "late_percent": 100.0 * out["late"] / max(1, out["wakes"])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--busy-runs", type=int, default=10)
    ap.add_argument("--json")
    args = ap.parse_args()
    rows: dict[str, Any] = {"idle": [], "busy": []}
    with tempfile.TemporaryDirectory() as tmp:
        for bus in ("relay", "remote"):
            rows["idle"].append(one_run(bus, Path(tmp) / f"idle-{bus}"))
            print(json.dumps(rows["idle"][-1]), flush=True)
        rows["wake_floor"] = wake_floor(30.0)
        print(json.dumps(rows["wake_floor"]), flush=True)
        spin = subprocess.Popen([sys.executable, "-c", SPIN])
        try:
            for i in range(args.busy_runs):
                rows["busy"].append(one_run("relay", Path(tmp) / f"busy-{i}"))
                print(json.dumps(rows["busy"][-1]), flush=True)
        finally:
            spin.kill()
            spin.wait()
    busy = rows["busy"]
    summary = {
        "busy_runs": len(busy),
        "busy_valid": sum(r["valid"] for r in busy),
        "busy_froze": sum(r["machine_froze"] for r in busy),
        "busy_missed_ticks": sum(r["missed_ticks"] for r in busy),
        "busy_missed_ticks_frozen": sum(r["missed_ticks_frozen"] for r in busy),
        "busy_hil_late_slots": sum(r["hil_late_slots"] for r in busy),
        "busy_hil_slots": sum(r["hil_slots"] for r in busy),
    }
    for r in rows["idle"]:
        print(f"{r['bus']:>7}: bench {r['bench_cores']:.2f} cores, HIL slots late > 1 ms "
              f"{r['hil_late_slots']} of {r['hil_slots']}, missed ticks {r['missed_ticks']}")
    print(f"beside a busy process: {summary['busy_valid']} of {summary['busy_runs']} runs "
          f"valid ({summary['busy_froze']} with a frozen machine), "
          f"{summary['busy_missed_ticks']} missed ticks "
          f"({summary['busy_missed_ticks_frozen']} while a CPU froze)")
    if args.json:
        Path(args.json).write_text(json.dumps({**rows, **summary}, indent=2))


if __name__ == "__main__":
    main()
