"""The pool of the session's bench runs (``tests/benchpool.py``): it makes only the runs the
collected tests ask for, all of them at the first request and at most ``jobs`` at once,
waits for every one before any test goes on, and hands each fixture its own run."""

from __future__ import annotations

import threading
import time
from typing import Any

import pytest

from tests import benchpool
from tests.benchpool import RUNS, BenchPool, Wanted, wanted
from tests.benchruns import FrozenRunsRepeated


@pytest.mark.parametrize(("fixtures", "keys"), [
    ([["tmp_path"]], []),
    ([["experiment2"]], ["experiment-2"]),
    ([["fallback_run", "tmp_path"], ["experiment2"]],
     ["experiment-2", "mid-fallback-default", "mid-fallback-sedan"]),
    ([["bench_logs"], ["sedan_paper5"], ["sedan_experiment2"], ["bench_logs"]],
     ["sedan-experiment-2", "identify", "sedan-paper-5"]),
])
def test_only_the_runs_the_tests_ask_for(fixtures, keys):
    assert wanted(fixtures) == keys


def test_every_fixture_names_runs_that_exist():
    assert {k for ks in benchpool.BY_FIXTURE.values() for k in ks} == set(RUNS)


class Recorder:
    """A runner that takes a little while and counts how many run at once."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.now = self.most = 0
        self.made: list[str] = []

    def __call__(self, key: str, w: Wanted) -> Any:
        with self.lock:
            self.now += 1
            self.most = max(self.most, self.now)
            self.made.append(key)
        time.sleep(0.2)  # long enough for every worker to have started on one
        with self.lock:
            self.now -= 1
        return (f"run {key}", f"report {w.scenario}@{w.profile}", [])


@pytest.mark.parametrize("jobs", [1, 2, 3])
def test_all_at_the_first_request_at_most_jobs_at_once(jobs):
    keys = list(RUNS)
    rec = Recorder()
    pool = BenchPool(keys, rec, jobs)
    assert rec.made == []  # nothing before a test asks
    assert pool.get("identify") == ("run identify", "report identify@None")
    assert sorted(rec.made) == sorted(keys) and rec.now == 0  # all made, none still running
    assert rec.most == jobs
    assert pool.get("sedan-paper-5") == ("run sedan-paper-5", "report paper-5@sedan")
    assert len(rec.made) == len(keys)  # a second request makes nothing again


def test_a_run_it_was_not_told_of_is_made_alone_when_asked():
    rec = Recorder()
    pool = BenchPool(["experiment-2"], rec, 2)
    assert pool.get("sedan-paper-5")[0] == "run sedan-paper-5"
    assert sorted(rec.made) == ["experiment-2", "sedan-paper-5"]


def test_a_repeat_is_said_to_the_test_that_asks(recwarn):
    pool = BenchPool(["identify"], lambda k, w: ("r", "p", [2]), 2)
    pool.get("identify")
    assert "identify: discarded 1 run(s)" in str(recwarn.pop(FrozenRunsRepeated).message)


def test_a_failed_run_fails_the_test_that_asks_for_it():
    def runner(key: str, w: Wanted) -> Any:
        if key == "identify":
            pytest.fail("identify: a platform stall in every one of 5 runs")
        return ("r", "p", [])

    pool = BenchPool(["identify", "experiment-2"], runner, 2)
    with pytest.raises(pytest.fail.Exception, match="every one of 5"):
        pool.get("identify")
    assert pool.get("experiment-2") == ("r", "p")


def test_one_at_a_time_on_native_vcan(monkeypatch):
    monkeypatch.setattr(benchpool, "native_vcan", lambda names: names == ["vcan1"])
    assert benchpool.jobs_here() == 1
    monkeypatch.setattr(benchpool, "native_vcan", lambda names: False)
    assert benchpool.jobs_here() == benchpool.JOBS == 2
