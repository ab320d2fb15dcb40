"""``cacc bench --monitor``'s cost: its own CPU with four vehicles live, and a replay.

    python bench/monitor_cost.py [--out DIR] [--json FILE]

Live: paper-5 on the bench with the monitor reading all four vehicles' buses (headless: the
same UI, drawn to no terminal), made again while the machine froze in it (as ``cacc bench
--attempts``). Timed: the CPU of the monitor's thread (reading the buses, the view, the
screen) from the moment the bench's buses are up to the moment the monitor lets them go,
over that wall time. Target: at most 5 % of a core, and the run as valid as without it. Its
start-up (importing textual, the first layout) is given beside it, over the whole life.

Replay: the four recordings of that run, merged and replayed at 20x through the same UI.
Timed: the wall time of reading the files plus the clock's, from its start to the last frame
taken; the UI's start-up (mounting the screen) is given beside it. Target: a 30 s
four-channel recording in under 2 s plus rendering (1.5 s of it the 20x clock itself).
"""

from __future__ import annotations

import argparse
import asyncio
import io
import platform
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from result_records import MonitorResult

from cacc import records

SCENARIO = "paper-5"
SPEED = 20.0
ATTEMPTS = 3


def main_thread_cpu() -> float:
    """CPU seconds of the main thread (the monitor's), read from any thread."""
    ident = threading.main_thread().ident
    assert ident is not None
    return time.clock_gettime(time.pthread_getcpuclockid(ident))


def live(out: Path) -> tuple[Any, float, tuple[float, float], list[Path]]:
    """The monitored run's report, the monitor thread's CPU seconds over its life, (CPU,
    wall) seconds while it read the last attempt's buses, and that attempt's recordings."""
    from cacc.scenario import load_scenario
    from cacc_hil.bench_monitor import run_monitored
    from cacc_hil.platform.retry import until_valid
    from cacc_hil.report.judge import build_report
    from cacc_hil.run import run_bench

    runs: list[Any] = []
    windows: list[tuple[float, float]] = []

    def once(on_buses: Any, _say: io.StringIO) -> Any:
        def timed(interface: str, channels: list[str], names: list[str]) -> Any:
            cpu0, wall0 = main_thread_cpu(), time.monotonic()
            close = on_buses(interface, channels, names)

            def closed() -> None:
                close()
                windows.append((main_thread_cpu() - cpu0, time.monotonic() - wall0))
            return closed

        def attempt(k: int) -> Any:
            run = run_bench(SCENARIO, out / f"run{k}", progress=None, on_buses=timed)
            runs.append(run)
            return build_report(run)

        report, _discarded = until_valid(attempt, lambda r: not r.machine_spoiled, ATTEMPTS)
        return report

    t0 = time.thread_time()
    report, _said, _view = run_monitored(load_scenario(SCENARIO), once, headless=True)
    return report, time.thread_time() - t0, windows[-1], list(runs[-1].logs)


def replay(logs: list[Path]) -> tuple[int, float, float, float]:
    """(frames, the recording's seconds, wall seconds to the last frame with the UI's
    start-up left out, the UI's start-up) at SPEED."""
    from cacc.monitor_app import MonitorApp, replay_source
    from cacc.platoon_view import PlatoonView
    from cacc.recording import ReplayClock, merged

    t0 = time.monotonic()
    frames = merged(logs)
    loaded = time.monotonic() - t0
    channels = sorted({f[0] for f in frames})
    clock = ReplayClock(frames, speed=SPEED)
    started: list[float] = []  # the clock's first reading: the UI is up

    def wall() -> float:
        now = time.monotonic()
        if not started:
            started.append(now)
        return now

    app = MonitorApp(PlatoonView(channels), replay_source(clock, wall), clock)
    took = [0.0]

    async def run() -> None:
        async with app.run_test(size=(180, 40)) as pilot:
            while not clock.done:
                await pilot.pause(0.02)
            took[0] = time.monotonic() - started[0]

    asyncio.run(run())
    return (len(frames), frames[-1][1] - frames[0][1], loaded + took[0],
            started[0] - t0 - loaded)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, help="keep the bench run here (default: a temp dir)")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp)
        report, ui_cpu, (live_cpu, live_s), logs = live(out)
        frames, log_s, wall, ui_start = replay([p for p in logs if p.suffix == ".log"])
    from cacc_hil.report import acceptance

    seconds = report.load.seconds if report.load else report.wall_seconds
    res = MonitorResult(
        machine=platform.node(), scenario=SCENARIO, vehicles=4,
        run_valid=not report.machine_spoiled and not acceptance.overloads(report),
        scenario_seconds=round(seconds, 2), live_seconds=round(live_s, 2),
        live_cpu_seconds=round(live_cpu, 3), live_cpu_percent=round(100.0 * live_cpu / live_s, 2),
        ui_cpu_seconds=round(ui_cpu, 3),
        bench_process_cpu_seconds=round(
            report.load.cpu_seconds.get("monitor", 0.0) if report.load else 0.0, 2),
        replay_frames=frames, replay_log_seconds=round(log_s, 2), replay_speed=SPEED,
        replay_wall_seconds=round(wall, 3), replay_ui_start_seconds=round(ui_start, 3))
    print(f"monitor, {res.vehicles} vehicles live ({SCENARIO}): {res.live_cpu_percent:.2f} % of "
          f"a core ({res.live_cpu_seconds:.2f} s over {res.live_seconds:.1f} s live; "
          f"{res.ui_cpu_seconds:.2f} s with its start-up; the whole bench process "
          f"{res.bench_process_cpu_seconds:.2f} s); run valid: {res.run_valid}")
    print(f"replay of {res.replay_frames} frames ({res.replay_log_seconds:.1f} s, "
          f"{len(logs)} recordings) at {SPEED:g}x: {res.replay_wall_seconds:.2f} s wall (reading "
          f"the files and the clock; the UI's start-up {res.replay_ui_start_seconds:.2f} s "
          "beside it)")
    if args.json:
        records.write(res, args.json)
    return 0 if res.run_valid else 1


if __name__ == "__main__":
    raise SystemExit(main())
