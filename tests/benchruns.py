"""Bench runs for the end-to-end tests: the first run the machine did not freeze in.

A run is discarded only when the machine spoiled it (``report.machine_spoiled``): a
platform stall, a slip while the machine ran nothing at all (a frozen virtual CPU), which
the bench cannot cause, and no overload. A bench that starved its own daemons, or was
starved by another program, fails the acceptance checks instead (``overloads``), in the
same run as a stall too: a clean repeat never excuses it.
"""

from __future__ import annotations

import subprocess
import sys
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

from cacc_hil.bench_monitor import OnBuses
from cacc_hil.platform import load
from cacc_hil.platform.retry import until_valid
from cacc_hil.platform.settle import before_repeat
from cacc_hil.report.judge import build_report
from cacc_hil.report.record import BenchReport
from cacc_hil.run import BenchRun, run_bench

# a virtual CPU here has frozen for 35-70 ms about once a minute in a bad hour (fresh-clone
# CI: three experiment-2 runs in a row); each discarded run costs only its own minute
ATTEMPTS = 5
BUSY_LIMIT = 420.0  # s a busy neighbour spins at most, whatever happens to the test
# a process spinning beside the suite already: the machine's own programs kept this share
# of all CPUs busy over NEIGHBOUR_SECONDS (one spinning process: 1 / CPUS, 0.50 here;
# nothing else running: under 0.01)
NEIGHBOUR_SHARE = 0.8 / load.CPUS
NEIGHBOUR_SECONDS = 1.0


class FrozenRunsRepeated(UserWarning):
    """A fixture made its bench run again for a platform stall: pytest's warnings
    summary shows it in the CI log, where the fixture's own output is captured."""


def clean_run(name: str, make_dir: Callable[[str], Path],
              actions: dict[float, Any] | None = None,
              profile: str | None = None,
              on_buses: OnBuses | None = None) -> tuple[BenchRun, BenchReport]:
    run, report, stalls = judged_run(name, make_dir, actions, profile, on_buses)
    warn_repeats(name, stalls)
    return run, report


def judged_run(name: str, make_dir: Callable[[str], Path],
               actions: dict[float, Any] | None = None,
               profile: str | None = None,
               on_buses: OnBuses | None = None) -> tuple[BenchRun, BenchReport, list[int]]:
    """The first run the machine did not spoil, its report, and the platform stalls of each
    run discarded before it; a failure when every run was spoiled."""
    def attempt(k: int) -> tuple[BenchRun, BenchReport]:
        run = run_bench(name, make_dir(f"{k}"), progress=None, actions=dict(actions or {}),
                        profile=profile, on_buses=on_buses)
        return run, build_report(run)

    said = f"{name}: a platform stall; "
    (run, report), discarded = until_valid(attempt, lambda r: not r[1].machine_spoiled,
                                           ATTEMPTS, settle=before_repeat(sys.stdout, prefix=said))
    stalls = [len(r.platform_stalls) for _, r in discarded]
    if report.machine_spoiled:
        pytest.fail(f"{name}: a platform stall in every one of {ATTEMPTS} runs "
                    f"(platform stalls per run: {[*stalls, len(report.platform_stalls)]})")
    return run, report, stalls


def warn_repeats(name: str, stalls: list[int]) -> None:
    """Say in pytest's warnings summary that ``name``'s fixture made its run again."""
    if stalls:
        warnings.warn(FrozenRunsRepeated(
            f"{name}: discarded {len(stalls)} run(s) with a platform stall (the machine froze "
            f"or the host took the CPUs; platform stalls per run: {stalls}); run "
            f"{len(stalls) + 1} was judged"), stacklevel=3)


@contextmanager
def busy_neighbour(share: Callable[[float], float] = load.own_busy_share
                   ) -> Iterator[subprocess.Popen[bytes] | None]:
    """One other process spinning on a CPU beside the bench, bounded in time; none of its
    own when one already is (``share`` of the CPUs kept busy over a second, before): the
    suite run beside a busy process, as CI's busy run is, would otherwise put two beside
    the bench, every CPU busy, which is not what the test claims to hold."""
    if share(NEIGHBOUR_SECONDS) >= NEIGHBOUR_SHARE:
        yield None
        return
    code = (f"import time\nend = time.monotonic() + {BUSY_LIMIT}\n"
            "while time.monotonic() < end:\n    pass\n")
    p = subprocess.Popen([sys.executable, "-c", code])
    try:
        yield p
    finally:
        p.kill()
        p.wait()
