"""The bench keeps its timing with one busy process beside it (started here, bounded in
time, unless one spins beside the suite already): paper-5 passes every acceptance check,
no daemon misses a tick but in a platform stall (the freeze probe saw its CPU run
nothing, or the host took the CPUs), and no drive-by-wire falls back."""

from __future__ import annotations

import pytest

from cacc_hil.platform import load
from cacc_hil.report import acceptance
from cacc_hil.world import dbw

from .benchruns import busy_neighbour, clean_run

pytestmark = [pytest.mark.processes, pytest.mark.slow]


@pytest.fixture(scope="module")
def paper5_beside_load(tmp_path_factory):
    with busy_neighbour():
        return clean_run("paper-5", lambda a: tmp_path_factory.mktemp(f"busy-paper-5-{a}"))


def test_paper5_passes_beside_a_busy_process(paper5_beside_load):
    run, report = paper5_beside_load
    assert acceptance.check(run, report) == []


def test_no_daemon_misses_a_tick_beside_a_busy_process(paper5_beside_load):
    run, report = paper5_beside_load
    assert run.freezes is not None  # the probe ran at the top priority: it can tell
    missed = {n: [m for m in d.missed_ticks if m.cause not in load.PLATFORM]
              for n, d in report.daemons.items()}
    assert missed == {n: [] for n in report.daemons}
    assert not [e for e in report.hil.dbw_events if e.code in dbw.FALLBACK_EVENTS]
    assert report.load is not None and report.load.machine_busy is not None
    assert report.load.machine_busy >= 0.45  # the neighbour really kept a CPU busy
