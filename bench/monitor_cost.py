"""``cacc bench --monitor``'s cost: its own CPU with four vehicles live, and a replay.

    python bench/monitor_cost.py [--out DIR] [--json FILE]

Live: paper-5 on the bench with the monitor reading all four vehicles' buses (headless: the
same UI, drawn to no terminal), made again while the machine froze in it (as ``cacc bench
--attempts``). Timed: the CPU of the monitor's thread (reading the buses through one
Notifier on its loop, the view, the screen) over the scenario's wall time. Target: at most
5 % of a core, and the run as valid as without it.

Replay: the four recordings of that run, merged and replayed at 20x through the same UI.
Timed: the wall time from the start to the last frame taken. Target: a 30 s four-channel
recording in under 2 s (1.5 s of it the 20x clock itself).
"""

from __future__ import annotations

import argparse
import asyncio
import io
import platform
import tempfile
import time
from pathlib import Path
from typing import Any

from result_records import MonitorResult

from cacc import records

SCENARIO = "paper-5"
SPEED = 20.0
ATTEMPTS = 3


def live(out: Path) -> tuple[Any, float, list[Path]]:
    """The monitored run's report, the monitor thread's CPU seconds, the recordings."""
    from cacc.scenario import load_scenario
    from cacc_hil.bench_monitor import run_monitored
    from cacc_hil.platform.retry import until_valid
    from cacc_hil.report.judge import build_report
    from cacc_hil.run import run_bench

    runs: list[Any] = []

    def once(on_buses: Any, _say: io.StringIO) -> Any:
        def attempt(k: int) -> Any:
            run = run_bench(SCENARIO, out / f"run{k}", progress=None, on_buses=on_buses)
            runs.append(run)
            return build_report(run)

        report, _discarded = until_valid(attempt, lambda r: not r.machine_spoiled, ATTEMPTS)
        return report

    t0 = time.thread_time()
    report, _said, _view = run_monitored(load_scenario(SCENARIO), once, headless=True)
    return report, time.thread_time() - t0, list(runs[-1].logs)


def replay(logs: list[Path]) -> tuple[int, float, float]:
    """(frames, the recording's seconds, wall seconds to the last frame) at SPEED."""
    from cacc.monitor_app import MonitorApp, replay_source
    from cacc.platoon_view import PlatoonView
    from cacc.recording import ReplayClock, merged

    t0 = time.monotonic()
    frames = merged(logs)
    channels = sorted({f[0] for f in frames})
    clock = ReplayClock(frames, speed=SPEED)
    app = MonitorApp(PlatoonView(channels), replay_source(clock), clock)
    took = [0.0]

    async def run() -> None:
        async with app.run_test(size=(180, 40)) as pilot:
            while not clock.done:
                await pilot.pause(0.02)
            took[0] = time.monotonic() - t0

    asyncio.run(run())
    return len(frames), frames[-1][1] - frames[0][1], took[0]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, help="keep the bench run here (default: a temp dir)")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp)
        report, ui_cpu, logs = live(out)
        frames, log_s, wall = replay([p for p in logs if p.suffix == ".log"])
    from cacc_hil.report import acceptance

    seconds = report.load.seconds if report.load else report.wall_seconds
    res = MonitorResult(
        machine=platform.node(), scenario=SCENARIO, vehicles=4,
        run_valid=not report.machine_spoiled and not acceptance.overloads(report),
        scenario_seconds=round(seconds, 2), ui_cpu_seconds=round(ui_cpu, 3),
        ui_cpu_percent=round(100.0 * ui_cpu / seconds, 2),
        bench_process_cpu_seconds=round(
            report.load.cpu_seconds.get("monitor", 0.0) if report.load else 0.0, 2),
        replay_frames=frames, replay_log_seconds=round(log_s, 2), replay_speed=SPEED,
        replay_wall_seconds=round(wall, 3))
    print(f"monitor, {res.vehicles} vehicles live ({SCENARIO}): {res.ui_cpu_percent:.2f} % of "
          f"a core ({res.ui_cpu_seconds:.2f} s over {res.scenario_seconds:.1f} s; the whole "
          f"bench process {res.bench_process_cpu_seconds:.2f} s); run valid: {res.run_valid}")
    print(f"replay of {res.replay_frames} frames ({res.replay_log_seconds:.1f} s, "
          f"{len(logs)} recordings) at {SPEED:g}x: {res.replay_wall_seconds:.2f} s wall")
    if args.json:
        records.write(res, args.json)
    return 0 if res.run_valid else 1


if __name__ == "__main__":
    raise SystemExit(main())
