"""Soak: the bench for a long time with faults sprinkled in; missed ticks, memory, frames.

    python bench/soak.py [--minutes 10] [--fault-every 20] [--out out/soak] [--json FILE]

Two followers (Table 2's vehicles 1 and 2) behind a leader whose acceleration is a slow sine,
for ``--minutes``, with a recoverable fault every ``--fault-every`` seconds, cycling through
the catalogue's benign ones on alternating vehicles (radar glitches and losses, duplicated,
reordered and delayed frames, counter jumps, floods, error frames, V2V losses and latency
spikes, a 20 ms SIGSTOP of a daemon), so that the platoon keeps driving in CACC or returns
to it. It reports:

* missed ticks per daemon: inside injected stalls, coinciding with a platform stall of the
  machine (a gap in the sensor frames or a burst of missed HIL steps), and the rest, which
  must be zero;
* memory: each process's resident set sampled every 10 s, its growth from the third
  minute's samples to the last minute's;
* frames: sent but not recorded, setpoints the drive-by-wire saw lost, V2V frames lost by
  the radio (injected).

Not part of the test suite (it takes its full time); the closing notes quote a run.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import yaml
from result_records import SoakDaemon, SoakFrames, SoakMemory, SoakResult

from cacc import records
from cacc.scenario import scenario_dir
from cacc_hil.hil_records import Stall, Started, events_of, read_summary
from cacc_hil.report.judge import build_report
from cacc_hil.report.parse import daemon_events
from cacc_hil.report.record import BenchReport
from cacc_hil.run import BenchRun, run_bench
from caccd.events import Overrun

SAMPLE_EVERY = 10  # s of scenario time between memory samples
WARMUP = 120.0  # s: rings, caches and allocator arenas fill up before this
MEMORY_BOUND_KB = 2048  # growth per process after warm-up that counts as a leak
# (kind, parameters): faults the platoon rides out or recovers from
BENIGN: list[tuple[str, dict[str, Any]]] = [
    ("offset", {"frame": "RADAR_TARGET", "signal": "spacing", "offset": 6.0, "duration": 0.02}),
    ("drop", {"frame": "RADAR_TARGET", "rate": 0.2, "duration": 2.0}),
    ("duplicate", {"frame": "IMU_ACCEL", "duration": 2.0}),
    ("reorder", {"frame": "WHEEL_SPEED", "duration": 2.0}),
    ("delay", {"frame": "IMU_ACCEL", "delay": 0.02, "duration": 2.0}),
    ("counter_jump", {"frame": "V2V_IN", "step": 3, "duration": 2.0}),
    ("flood", {"period": 0.002, "duration": 1.0}),
    ("error_frames", {"period": 0.01, "duration": 1.0}),
    ("v2v_loss", {"duration": 0.5}),  # ACC_FALLBACK, then CACC after 2 s
    ("v2v_latency", {"delay": 0.04, "duration": 1.0}),
    ("sigstop", {"duration": 0.02}),  # 2 ticks: below the actuator timeout
]


def soak_scenario(out: Path, minutes: float, every: float) -> Path:
    duration = minutes * 60.0
    faults = []
    t, n = every, 0
    while t < duration - 10.0:
        kind, params = BENIGN[n % len(BENIGN)]
        faults.append({"kind": kind, "vehicle": 1 + n % 2, "start": round(t, 2), **params})
        t, n = t + every, n + 1
    cfg = scenario_dir().parent
    doc = {
        "name": "soak", "description": f"soak: {minutes:g} min, {len(faults)} faults",
        "duration": duration, "plant_step": 0.001,
        "leader": {"tau": 0.067, "delay": 0.15, "speed": 15.0,
                   "profile": {"kind": "sine", "amplitude": 0.5, "frequency": 0.3,
                               "start": 5.0}},
        "followers": [{"config": str(cfg / "vehicle1.yaml"), "speed": 15.0},
                      {"config": str(cfg / "vehicle2.yaml"), "speed": 15.0}],
        "driver": {"engage": 0.0, "brake": None},
        "faults": faults,
    }
    out.mkdir(parents=True, exist_ok=True)
    path = out / "soak.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def rss_kb(pid: int) -> int | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--fault-every", type=float, default=20.0, metavar="S")
    ap.add_argument("--out", type=Path, default=Path("out/soak"))
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    path = soak_scenario(args.out, args.minutes, args.fault_every)
    samples: dict[str, list[tuple[float, int]]] = {}

    def sample(t: float) -> Any:
        def take(run: BenchRun) -> None:
            for p in run.procs:
                kb = rss_kb(p.popen.pid)
                if kb is not None:
                    samples.setdefault(p.name, []).append((t, kb))
        return take

    duration = args.minutes * 60.0
    actions = {float(t): sample(float(t)) for t in range(SAMPLE_EVERY, int(duration),
                                                         SAMPLE_EVERY)}
    t0 = time.monotonic()
    run = run_bench(str(path), args.out / "run", progress=sys.stderr, actions=actions)
    report = build_report(run)
    result = summarise(run, report, samples, duration, round(time.monotonic() - t0, 1))
    print_result(result)
    records.write(result, args.out / "soak.json")
    if args.json:
        records.write(result, Path(args.json))
    ok = all(d.missed_other == 0 for d in result.daemons.values()) and all(
        m.growth_kb is None or m.growth_kb <= MEMORY_BOUND_KB for m in result.memory.values())
    return 0 if ok else 1


def summarise(run: BenchRun, report: BenchReport, samples: dict[str, list[tuple[float, int]]],
              duration: float, wall_seconds: float) -> SoakResult:
    t0 = events_of(run.hil_events, Started)[0].wall
    stalls = [s.t for s in report.platform_stalls]
    hil_stalls = [s.t for s in events_of(run.hil_events, Stall)]
    machine = stalls + hil_stalls
    daemons = {}
    for i, name in enumerate(run.names):
        stops = [(f.start, f.end) for f in run.scenario.faults
                 if f.kind == "sigstop" and f.vehicle == i + 1]
        injected = platform = other = 0
        for _line, ev in daemon_events(run.out / "logs" / f"caccd-{name}.out"):
            if not isinstance(ev, Overrun):
                continue
            t, missed = ev.wall - t0, ev.missed
            if any(a - 0.05 <= t <= b + 0.2 for a, b in stops):
                injected += missed
            elif any(abs(t - m) <= 0.5 for m in machine):
                platform += missed
            else:
                other += missed
        d = report.daemons[name]
        daemons[name] = SoakDaemon(injected, platform, other, d.late_p99_ms, d.late_max_ms,
                                   [m.to for m in d.mode_changes])
    memory = {}
    for proc, pts in samples.items():
        early = [kb for t, kb in pts if WARMUP <= t < WARMUP + 60.0]
        late = [kb for t, kb in pts if t >= duration - 60.0]
        growth = (sorted(late)[len(late) // 2] - sorted(early)[len(early) // 2]
                  if early and late else None)
        memory[proc] = SoakMemory(pts[0][1] if pts else None,
                                  sorted(early)[len(early) // 2] if early else None,
                                  pts[-1][1] if pts else None, growth)
    hil = read_summary(run.out)
    frames = {n: SoakFrames(f.missing, hil.frames[i].setpoints.get("lost", 0),
                            hil.frames[i].v2v_in_lost)
              for i, (n, f) in enumerate(report.frames.items())}
    return SoakResult(duration / 60.0, len(run.scenario.faults), stalls,
                      len(hil_stalls), daemons, memory, frames, hil.deadline, wall_seconds)


def print_result(r: SoakResult) -> None:
    print(f"soak: {r.minutes:g} min, {r.faults} faults injected, wall {r.wall_seconds} s")
    print(f"{'daemon':<8} {'missed: injected':>16} {'platform':>9} {'other':>6} "
          f"{'late p99':>9} {'late max':>9}")
    for n, d in r.daemons.items():
        print(f"{n:<8} {d.missed_injected:>16} {d.missed_platform:>9} {d.missed_other:>6} "
              f"{d.late_p99_ms or 0:>7.2f}ms {d.late_max_ms or 0:>7.2f}ms")
    print(f"{'process':<14} {'RSS first':>10} {'after 2 min':>12} {'last':>8} {'growth':>8}")
    for p, m in r.memory.items():
        g = "?" if m.growth_kb is None else f"{m.growth_kb:+d}"
        print(f"{p:<14} {m.first_kb:>8}kB {m.after_warmup_kb or 0:>10}kB "
              f"{m.last_kb:>6}kB {g:>6}kB")
    for n, f in r.frames.items():
        print(f"{n}: {f.missing_from_recording} frames sent but not recorded, "
              f"{f.dbw_setpoints_lost} setpoints lost, {f.v2v_lost_by_radio} V2V frames "
              "lost by the radio (injected)")
    print(f"platform stalls of the machine: {len(r.platform_stall_times)}; HIL stall events: "
          f"{r.hil_stall_events}")

if __name__ == "__main__":
    sys.exit(main())
