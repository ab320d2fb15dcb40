"""``cacc bench --scenario NAME --out DIR``: the HIL bench with one caccd per follower."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_subparser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="run a scenario on the HIL bench (real processes)")
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--scenario", help="scenario name or YAML path")
    what.add_argument("--faults", nargs="*", metavar="FAULT",
                      help="run the fault catalogue (config/scenarios/faults/), or only the "
                           "named faults, and print the table")
    p.add_argument("--table", metavar="FILE",
                   help="with --faults: also write the table here (e.g. FAULTS.md)")
    p.add_argument("--jobs", type=int, default=1, metavar="N",
                   help="with --faults: run N faults at once, each on its own relay (native "
                        "vcan runs them one after the other: they would share vcan1)")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--bus", choices=("auto", "socketcan", "relay", "remote"), default="auto",
                   help="auto: native vcan channels when present, else the bench's relay "
                        "(one process for every channel, which also records); remote: one "
                        "python-can-remote server per channel (the earlier design)")
    p.add_argument("--priority", choices=("auto", "normal"), default="auto",
                   help="auto: run the bench's processes under SCHED_FIFO where permitted "
                        "(root or CAP_SYS_NICE), as a vehicle PC runs its controller; normal: "
                        "the default scheduler")
    p.add_argument("--time-scale", type=float, default=1.0, metavar="K",
                   help="run the whole bench K times slower than real time, daemons' clocks "
                        "included (for emulated machines, e.g. the VM test stage)")
    p.set_defaults(func=_do_bench)


def _do_bench(args: argparse.Namespace) -> int:
    if args.faults is not None:
        return _do_faults(args)
    from .bench import run_bench
    from .report import build_report, summary_text

    run = run_bench(args.scenario, Path(args.out), progress=sys.stderr, bus=args.bus,
                    time_scale=args.time_scale, priority=args.priority)
    report = build_report(run)
    print(summary_text(report))
    print(f"report: {Path(args.out) / 'report.md'}")
    return 0 if report.all_processes_exited else 1


def _do_faults(args: argparse.Namespace) -> int:
    from .catalogue import run_catalogue, write

    out = Path(args.out)
    rows = run_catalogue(out, only=args.faults or None, bus=args.bus,
                         time_scale=args.time_scale, progress=sys.stderr,
                         jobs=args.jobs)
    text = write(rows, out)
    print(text)
    if args.table:
        Path(args.table).write_text(text)
    print(f"table: {out / 'faults.md'}")
    return 0 if all(r.passed for r in rows if r.supported) else 1
