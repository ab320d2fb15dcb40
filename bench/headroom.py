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
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from cacc_hil import acceptance
from cacc_hil.bench import run_bench
from cacc_hil.report import build_report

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
