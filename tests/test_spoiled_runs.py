"""What a judged bench run is made again for: a platform stall with no overload, and nothing
else. A run in which the machine froze and the bench also starved its daemons fails as it
is, in ``cacc bench --attempts`` (test_bench_attempts.py), the fault catalogue, the vcan
stage and the end-to-end tests alike: a clean repeat never excuses an overload."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from cacc.scenario import load_scenario
from cacc_hil.platform import settle
from cacc_hil.platform.retry import run_spoiled
from cacc_hil.report.tables import Slip
from cacc_hil.suites import catalogue
from cacc_hil.suites.catalogue import Row, bench_problems, catalogue_files

STALL = Slip("sensor frames on vcan1", 4.2, 61.0, True, "machine froze")
OVERLOAD = Slip("radar timeout on vcan1", 4.3, 55.0, True, "bench overload")


@pytest.mark.parametrize(("stalls", "overloads", "spoiled"), [
    (0, 0, False),  # a clean run
    (1, 0, True),  # the machine froze, nothing else: made again
    (3, 0, True),
    (0, 1, False),  # an overload alone: the bench's failure
    (1, 1, False),  # both: the overload is judged, not excused by a repeat
    (2, 5, False),
])
def test_only_a_stall_without_an_overload_is_made_again(stalls, overloads, spoiled):
    assert run_spoiled(stalls, overloads) is spoiled


def report(stalls: int, overloads: int) -> SimpleNamespace:
    return SimpleNamespace(valid=not stalls, platform_stalls=[STALL] * stalls,
                           overloads=[OVERLOAD] * overloads,
                           machine_spoiled=run_spoiled(stalls, overloads))


@pytest.mark.parametrize(("verdicts", "runs"), [
    ([(0, 0)], 1),
    ([(1, 0), (0, 0)], 2),
    ([(1, 0)] * 5, 5),  # ATTEMPTS, the last one kept as it is
    ([(1, 1), (0, 0)], 1),  # froze and starved: its row fails, no repeat
    ([(1, 0), (0, 1), (0, 0)], 2),
])
def test_the_catalogue_makes_a_fault_run_again_only_when_the_machine_spoiled_it(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path, verdicts: list[tuple[int, int]],
        runs: int):
    assert catalogue.ATTEMPTS == 5
    path = next(p for p in catalogue_files() if "radar-dropout" in p.name)
    sc = load_scenario(str(path))
    made: list[Any] = []

    def runner(*_a: Any, **_k: Any) -> SimpleNamespace:
        made.append(report(*verdicts[len(made)]))
        return SimpleNamespace(wall_seconds=12.0, report=made[-1])

    waits: list[float] = []
    monkeypatch.setattr(settle, "wait_for_calm", lambda time_scale: waits.append(time_scale))
    monkeypatch.setattr(catalogue, "build_report", lambda run: run.report)
    monkeypatch.setattr(catalogue, "evaluate", lambda run, rep, sc: Row(
        name="radar-dropout", fault="", expected="", reaction="mode", modes_expected=[],
        problems=bench_problems(rep)))
    row = catalogue._run_fault(path, sc, tmp_path, "relay", 1.0, None, runner)
    assert len(made) == runs and row.discarded_runs == runs - 1
    assert waits == [1.0] * (runs - 1)  # calm again before each repeat, at the runs' scale
    stalls, overloads = verdicts[runs - 1]
    assert row.passed is (not stalls and not overloads)


@pytest.mark.parametrize(("stalls", "overloads", "said"), [
    (0, 0, []),
    (1, 0, ["platform stall"]),
    (0, 1, ["bench overload: radar timeout on vcan1 at t = 4.30 s"]),
    (1, 1, ["platform stall", "bench overload: radar timeout on vcan1 at t = 4.30 s"]),
])
def test_a_fault_row_fails_on_the_bench_timing_whatever_the_fault_did(stalls, overloads,
                                                                      said):
    got = bench_problems(report(stalls, overloads))  # type: ignore[arg-type]
    assert [g.split(":")[0] if g.startswith("platform") else g for g in got] == said
