"""``cacc bench --scenario NAME --out DIR``: the HIL bench with one caccd per follower."""

from __future__ import annotations

import argparse
import shutil
import sys
from collections.abc import Callable
from pathlib import Path
from typing import IO, TYPE_CHECKING

if TYPE_CHECKING:
    from cacc_hil.report.record import BenchReport

# interface, channels, names -> the closer, called before the bench takes them down
OnBuses = Callable[[str, list[str], list[str]], Callable[[], None]]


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
    p.add_argument("--profile", metavar="NAME|FILE",
                   help="run every follower on this vehicle profile (a shipped one, e.g. "
                        "sedan, or a file), each of its channels its own bus")
    # the choices are cacc_hil.bus.buses.BUSES, written out so that `cacc --help` imports no bus
    p.add_argument("--bus", choices=("auto", "socketcan", "relay", "relay-tcp", "remote"),
                   default="auto",
                   help="auto: native vcan channels when present, else the bench's relay "
                        "(one process for every channel, which also records, on a Unix "
                        "socket); relay-tcp: the relay on 127.0.0.1; remote: one "
                        "python-can-remote server per channel (the earlier design)")
    p.add_argument("--priority", choices=("auto", "normal"), default="auto",
                   help="auto: run the bench's processes under SCHED_FIFO where permitted "
                        "(root or CAP_SYS_NICE), as a vehicle PC runs its controller; normal: "
                        "the default scheduler")
    # bench.DMA_LATENCY_DEFAULT, not imported: the CLI loads the bench only to run it
    p.add_argument("--cpu-dma-latency", type=_latency, default=0, metavar="US",
                   help="hold /dev/cpu_dma_latency at US microseconds while the bench runs, "
                        "where permitted; default 0, as cyclictest: idle CPUs poll and a "
                        "timer wakes its process at once; off: the CPUs' idle states as "
                        "they are")
    p.add_argument("--attempts", type=int, default=1, metavar="N",
                   help="with --scenario: run it again, up to N runs in all, while the "
                        "machine stalled in it (a platform stall: the freeze probe saw a CPU "
                        "stop, or the host took the CPUs) and nothing overloaded; each "
                        "discarded run is kept in DIR-froze-K")
    p.add_argument("--time-scale", type=float, default=1.0, metavar="K",
                   help="run the whole bench K times slower than real time, daemons' clocks "
                        "included (for emulated machines, e.g. the VM test stage)")
    p.add_argument("--monitor", action="store_true",
                   help="with --scenario: show cacc monitor on the bench's buses while it "
                        "runs, in place of the progress bar (the monitor extra)")
    p.set_defaults(func=_do_bench)


def _latency(text: str) -> int | None:
    if text == "off":
        return None
    try:
        us = int(text)
    except ValueError:
        us = -1
    if us < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: microseconds (0 or more) or off")
    return us


def _do_bench(args: argparse.Namespace) -> int:
    if args.faults is not None:
        return _do_faults(args)
    from cacc_hil.report.render import summary_text

    out = Path(args.out)
    if args.monitor:
        report = _monitored(args, out)
    else:
        report = first_valid(lambda: _run_once(args, out), out, max(1, args.attempts),
                             sys.stderr)
    print(summary_text(report))
    print(f"report: {out / 'report.md'}")
    return 0 if report.all_processes_exited else 1


def _run_once(args: argparse.Namespace, out: Path, on_buses: OnBuses | None = None,
              progress: IO[str] | None = sys.stderr) -> BenchReport:
    from cacc_hil.report.judge import build_report
    from cacc_hil.run import run_bench

    run = run_bench(args.scenario, out, progress=progress, bus=args.bus,
                    time_scale=args.time_scale, priority=args.priority,
                    dma_latency=args.cpu_dma_latency, profile=args.profile,
                    on_buses=on_buses)
    return build_report(run)


def _monitored(args: argparse.Namespace, out: Path) -> BenchReport:
    """The run (and its attempts) under ``cacc monitor``; what it said, after the UI."""
    from cacc.scenario import load_scenario, with_profile
    from cacc_hil.bench_monitor import run_monitored
    from cacc_hil.run import resolved_profile

    sc = with_profile(load_scenario(args.scenario), resolved_profile(args.profile))

    def once(on_buses: OnBuses, say: IO[str]) -> BenchReport:
        return first_valid(lambda: _run_once(args, out, on_buses, None), out,
                           max(1, args.attempts), say)

    report, said, _view = run_monitored(sc, once)
    sys.stderr.write(said)
    return report


def first_valid(run: Callable[[], BenchReport], out: Path, attempts: int,
                say: IO[str]) -> BenchReport:
    """``run()`` into ``out`` until a run is one the machine did not spoil, at most
    ``attempts`` runs; each discarded run's folder moves to ``out-froze-K``. A run is
    discarded only for a platform stall with no overload (``report.machine_spoiled``): one
    that also starved its daemons is reported as it is. The last run's report is returned
    whatever it says: one that froze every time still shows it."""
    from cacc_hil.platform import load, settle
    from cacc_hil.platform.retry import until_valid
    from cacc_hil.report.render import slip_text

    def keep(k: int, report: BenchReport) -> None:
        kept = out.with_name(f"{out.name}-froze-{k + 1}")
        shutil.rmtree(kept, ignore_errors=True)
        out.rename(kept)
        stall = report.platform_stalls[0]
        what, evidence = load.STALLED[stall.cause]
        say.write(f"{what} during run {k + 1} ({slip_text(stall)}; {evidence}): it is kept "
                  f"in {kept}; running the scenario again\n")

    report, _discarded = until_valid(lambda _k: run(), lambda r: not r.machine_spoiled, attempts,
                                     keep, settle.before_repeat(say))
    return report


def _do_faults(args: argparse.Namespace) -> int:
    from cacc_hil.suites.catalogue import run_catalogue, write

    out = Path(args.out)
    rows = run_catalogue(out, only=args.faults or None, bus=args.bus,
                         time_scale=args.time_scale, progress=sys.stderr,
                         jobs=args.jobs, dma_latency=args.cpu_dma_latency)
    text = write(rows, out)
    print(text)
    if args.table:
        Path(args.table).write_text(text)
    print(f"table: {out / 'faults.md'}")
    return 0 if all(r.passed for r in rows if r.supported) else 1
