"""How long a platoon this machine runs on the bench in real time, stepping N up.

    python bench/scale.py [--sizes 1,2,3,4,6,8] [--seconds 15] [--json FILE]

Each size is a homogeneous platoon of vehicle-1 clones (Table 2: tau 0.067 s, D 0.3 s)
behind the paper-5 leader, each follower on its own channel with its own caccd, all on this
machine with the HIL and the relay. Reported per size: ticks the daemons missed during the
scenario and whose doing each was (``missed_by_cause``: the machine froze, the bench's own
load, other load), the HIL's publication slots sent more than 1 ms late and its longest
skip, the bench's CPU in cores and
the machine's, bus load per channel (at 500 kbit/s, ~130 bits per 8-byte frame), platform
stalls and overloads. A run that only the machine spoiled (the freeze probe saw a virtual
CPU stop, every missed tick inside one, no overload: not the bench's doing) is run again, up
to three times; ``attempts`` says how many.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import yaml
from result_records import Discarded, ScaleFailure, ScaleResult, ScaleRow

from cacc import records
from cacc.contract import channel_name
from cacc.errors import BenchError
from cacc_hil.platform import settle
from cacc_hil.platform.load import PLATFORM
from cacc_hil.platform.retry import machine_spoiled, until_valid
from cacc_hil.report.judge import build_report
from cacc_hil.run import run_bench

ROOT = Path(__file__).resolve().parents[1]

BITRATE = 500_000  # bit/s
FRAME_BITS = 130  # standard 11-bit frame, 8 bytes, with worst-case stuffing
ATTEMPTS = 3  # runs of one size while the machine froze in each (tests/benchruns.py: 5)


def platoon(n: int, seconds: float, where: Path) -> Path:
    base = yaml.safe_load((ROOT / "config" / "vehicle1.yaml").read_text())
    followers = []
    for i in range(1, n + 1):
        cfg = json.loads(json.dumps(base))
        cfg["vehicle"]["id"] = i
        if i > 1:  # behind another clone
            cfg["preceding"]["tau"], cfg["preceding"]["delay"] = 0.067, 0.3
        cfg["bus"]["channel"] = channel_name(i)
        path = where / f"clone{i}.yaml"
        path.write_text(yaml.safe_dump(cfg))
        followers.append({"config": str(path), "speed": 10.0,
                          **({"spacing": 19.5} if i == 1 else {})})
    sc = yaml.safe_load((ROOT / "config" / "scenarios" / "paper-5.yaml").read_text())
    sc.update(name=f"scale-{n}", duration=seconds, followers=followers)
    path = where / f"scale-{n}.yaml"
    path.write_text(yaml.safe_dump(sc))
    return path


def cpu_times() -> tuple[float, float]:
    vals = [float(x) for x in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
    idle = vals[3] + vals[4]
    return sum(vals) - idle, sum(vals)


def measure(n: int, seconds: float, where: Path, attempt: int) -> ScaleRow:
    """One run of an n-follower platoon: the row of the scale table."""
    path = platoon(n, seconds, where)
    busy0, tot0 = cpu_times()
    t0 = time.monotonic()
    run = run_bench(str(path), where / f"out-{n}-{attempt}", progress=None)
    wall = time.monotonic() - t0
    busy1, tot1 = cpu_times()
    rep = build_report(run, plot=False)
    daemons = rep.daemons.values()
    frames = max(f.recorded for f in rep.frames.values())
    hd = rep.hil.deadline
    modes = [m.to for d in daemons for m in d.mode_changes]
    causes: dict[str, int] = {}
    for d in daemons:
        for m in d.missed_ticks:
            causes[m.cause] = causes.get(m.cause, 0) + m.missed
    return ScaleRow(
        followers=n,
        missed_ticks=sum(d.missed_in_scenario for d in daemons),
        # whose doing each missed tick was (cacc_hil.platform.load): "machine froze" or the load
        missed_by_cause=causes,
        hil_longest_skip=hd.longest_skip,
        worst_daemon_late_p99_ms=max(d.late_p99_ms or 0 for d in daemons),
        hil_late_slots=hd.late_slots, hil_slots=hd.slots, hil_skipped_slots=hd.skipped_slots,
        bench_cores=rep.load.bench_cores if rep.load else 0.0,
        cpu_percent_of_machine=100 * (busy1 - busy0) / (tot1 - tot0),
        bus_load_percent=100 * frames * FRAME_BITS / (wall * BITRATE),
        left_cacc=any(m in ("SAFE_STOP", "ACC_FALLBACK") for m in modes),
        platform_stalls=len(rep.platform_stalls), overloads=len(rep.overloads), wall_s=wall)

def froze(row: ScaleRow) -> bool:
    """The machine, and only the machine, spoiled this run (``cacc_hil.platform.retry.
    machine_spoiled``): a platform stall or a tick missed while the freeze probe saw a
    virtual CPU stop or the host took the CPUs (``load.PLATFORM``), every missed tick
    missed so, no overload. A run that also missed
    a tick for another cause is the bench's, and is not run again."""
    return machine_spoiled(bool(row.platform_stalls), row.overloads, row.missed_ticks,
                           sum(row.missed_by_cause.get(c, 0) for c in PLATFORM))


def measured(n: int, seconds: float, where: Path) -> ScaleRow:
    """The row of size n: run again while the machine froze (the freeze probe saw a
    virtual CPU stop, which says nothing of the bench), at most ATTEMPTS times; the row
    says how many runs it took, what the discarded ones missed (``discarded``), and keeps
    the last one's figures if every one froze."""
    row, frozen = until_valid(lambda k: measure(n, seconds, where, k + 1),
                              lambda r: not froze(r), ATTEMPTS,
                              settle=settle.before_repeat(sys.stderr))
    discarded = [Discarded(r.missed_by_cause, r.platform_stalls) for r in frozen]
    return dataclasses.replace(row, attempts=len(frozen) + 1, discarded=discarded)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sizes", default="1,2,4,6,8,10,12")
    ap.add_argument("--seconds", type=float, default=15.0)
    ap.add_argument("--json")
    args = ap.parse_args()
    rows: list[ScaleRow] = []
    failure = None
    with tempfile.TemporaryDirectory() as tmp:
        for n in (int(x) for x in args.sizes.split(",")):
            try:
                rows.append(measured(n, args.seconds, Path(tmp)))
            except BenchError as err:
                failure = ScaleFailure(n, str(err).split(" (see")[0])
                print(json.dumps(dataclasses.asdict(failure)), flush=True)
                break
            print(json.dumps(dataclasses.asdict(rows[-1])), flush=True)
    result = ScaleResult(platform.platform(), args.seconds, rows, failure)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {args.seconds:g} s runs")
    print("\n".join(table(result)))
    if args.json:
        records.write(result, Path(args.json))


def table(result: ScaleResult) -> list[str]:
    """The scale table as text, one line per platoon size (BENCHMARKS.md quotes it)."""
    lines = [f"{'N':>3} {'missed':>7} {'late p99':>9} {'HIL late':>11} {'bench':>6} "
             f"{'CPU %':>6} {'bus %':>6} {'left CACC':>9} {'plat.stalls':>11}"]
    for r in result.rows:
        lines.append(f"{r.followers:>3} {r.missed_ticks:>7} {r.worst_daemon_late_p99_ms:>7.2f}ms "
                     f"{r.hil_late_slots:>4}/{r.hil_slots:<6} {r.bench_cores:>6.2f} "
                     f"{r.cpu_percent_of_machine:>6.1f} {r.bus_load_percent:>6.1f} "
                     f"{'yes' if r.left_cacc else 'no':>9} {r.platform_stalls:>11}")
    if result.failed is not None:
        lines.append(f"{result.failed.followers:>3} did not run: {result.failed.why}")
    return lines

if __name__ == "__main__":
    main()
