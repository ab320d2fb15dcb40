"""``cacc bench --scenario NAME --out DIR``: the HIL bench with one caccd per follower."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_subparser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="run a scenario on the HIL bench (real processes)")
    p.add_argument("--scenario", required=True, help="scenario name or YAML path")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--bus", choices=("auto", "socketcan", "remote"), default="auto",
                   help="auto: native vcan channels when present, else python-can-remote")
    p.add_argument("--time-scale", type=float, default=1.0, metavar="K",
                   help="run the whole bench K times slower than real time, daemons' clocks "
                        "included (for emulated machines, e.g. the VM test stage)")
    p.set_defaults(func=_do_bench)


def _do_bench(args: argparse.Namespace) -> int:
    from .bench import run_bench
    from .report import build_report, summary_text

    run = run_bench(args.scenario, Path(args.out), progress=sys.stderr, bus=args.bus,
                    time_scale=args.time_scale)
    report = build_report(run)
    print(summary_text(report))
    print(f"report: {Path(args.out) / 'report.md'}")
    return 0 if report["all_processes_exited"] else 1
