"""The session's bench runs that no test needs alone, made two at a time.

Most bench fixtures judge a run's own acceptance checks, and a paper-5 run of the relay
bench takes about 0.4 cores (BENCHMARKS.md), so two side by side leave the machine half
idle: the fault catalogue holds every bound four at a time, beside a busy process too
(docs/faults.md). The first test that asks for one of these runs makes every run the
collected tests will ask for, ``JOBS`` at a time, and waits for all of them, so that no
other test (the busy-neighbour test, the catalogue, the monitored paper-5) runs beside
them. On native vcan every run needs the same channels, so they run one after another.
Side by side the runs share this process, where each builds its report, but nothing a run
times is stamped here: the daemons, the HIL, the sd_notify recorder (``cacc_hil.notify``)
and the freeze probe are processes of their own.

Runs that must be alone stay out: paper-5 under the monitor, paper-5 beside a busy process
(``test_bench_beside_load``), the catalogue, and the runs with actions of their own.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from cacc_hil.bus.buses import native_vcan
from cacc_hil.report.record import BenchReport
from cacc_hil.run import BenchRun

from .benchruns import judged_run, warn_repeats

JOBS = 2  # runs at once: two benches of at most four followers, under a core between them


@dataclass(frozen=True)
class Wanted:
    scenario: str
    profile: str | None = None


# each run by its key, longest first (55 s, 55 s, 45 s, 30 s each), so that pairs end together
RUNS = {
    "experiment-2": Wanted("experiment-2"),
    "sedan-experiment-2": Wanted("experiment-2", "sedan"),
    "identify": Wanted("identify"),
    "sedan-paper-5": Wanted("paper-5", "sedan"),
    "mid-fallback-default": Wanted("mid-platoon-fallback"),
    "mid-fallback-sedan": Wanted("mid-platoon-fallback", "sedan"),
}
# the fixture that asks for each run, by the name a test asks for it under
BY_FIXTURE = {
    "experiment2": ("experiment-2",),
    "sedan_experiment2": ("sedan-experiment-2",),
    "bench_logs": ("identify",),
    "sedan_paper5": ("sedan-paper-5",),
    "fallback_run": ("mid-fallback-default", "mid-fallback-sedan"),
}

Result = tuple[BenchRun, BenchReport, list[int]]
Runner = Callable[[str, Wanted], Result]


def wanted(fixture_names: Iterable[Iterable[str]]) -> list[str]:
    """The keys of the runs that tests asking for these fixtures need, in RUNS' order."""
    asked = {k for names in fixture_names for n in names for k in BY_FIXTURE.get(n, ())}
    return [k for k in RUNS if k in asked]


def jobs_here() -> int:
    """JOBS on the relay; 1 where the bench runs on native vcan (every run needs vcan1)."""
    return 1 if native_vcan(["vcan1"]) else JOBS


class BenchPool:
    """``get(key)`` gives a run's (BenchRun, BenchReport); the first call makes them all."""

    def __init__(self, keys: list[str], runner: Runner, jobs: int) -> None:
        self.keys, self.runner, self.jobs = keys, runner, jobs
        self._done: dict[str, Future[Result]] | None = None
        self._lock = threading.Lock()

    def get(self, key: str) -> tuple[BenchRun, BenchReport]:
        with self._lock:
            if self._done is None:
                self._done = self._make_all()
        if key not in self._done:  # asked for by a fixture BY_FIXTURE does not name
            self._done[key] = self._make_one(key)
        run, report, stalls = self._done[key].result()
        warn_repeats(key, stalls)
        return run, report

    def _make_all(self) -> dict[str, Future[Result]]:
        keys = list(self.keys)
        with ThreadPoolExecutor(max_workers=max(1, self.jobs)) as pool:  # waits on processes
            done = {k: pool.submit(self.runner, k, RUNS[k]) for k in keys}
        return done  # the with-block waited for every run

    def _make_one(self, key: str) -> Future[Result]:
        f: Future[Result] = Future()
        f.set_result(self.runner(key, RUNS[key]))
        return f


def bench_runner(tmp: Callable[[str], Path]) -> Runner:
    def run(key: str, w: Wanted) -> Result:
        return judged_run(w.scenario, lambda a: tmp(f"{key}-{a}"), profile=w.profile)

    return run
