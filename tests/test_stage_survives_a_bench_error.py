"""A run the bench could not finish (its HIL exited early or ran out of time: ``BenchError``)
fails its scenario with the bench's line, which names the log to read; the VM stage goes on
with its other scenarios and writes ``stage.json`` (``vcan_stage.not_run``). Before, the
error ended the whole stage and no later scenario ran."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from cacc import records
from cacc.errors import BenchError
from cacc_hil.suites import vcan_stage
from cacc_hil.suites.stage_record import ScenarioResult, Stage
from cacc_hil.suites.vcan_stage import _verdict, finish_captures, not_run

from .reporttools import scenario_result, stage

SCENARIO = SimpleNamespace(name="experiment-2", duration=30.0)
ERROR = BenchError("experiment-2: the HIL exited early (see run0/logs/hil.log and "
                   "logs/caccd-*.out)")


def failed() -> ScenarioResult:
    return not_run(SCENARIO, 12.0, 95.678, ERROR)  # type: ignore[arg-type]


def test_the_error_is_the_scenarios_problem():
    r = failed()
    assert r.problems == ["the bench could not run it: experiment-2: the HIL exited early "
                             "(see run0/logs/hil.log and logs/caccd-*.out)"]
    assert not r.machine_spoiled and r.overloads == [] and r.platform_stalls == []
    assert (r.wall_seconds, r.time_scale, r.duration) == (95.68, 12.0, 30.0)


def test_the_verdict_fails_the_stage_and_names_it():
    doc = stage({"paper-5": scenario_result(wall_seconds=300.0, time_scale=8.0),
                 "experiment-2": failed()})
    code, text = _verdict(doc)
    assert code == 1
    assert text.splitlines()[:3] == [
        "paper-5: ok (300 s wall at 8x)", "experiment-2: FAILED (96 s wall at 12x)",
        "  - the bench could not run it: experiment-2: the HIL exited early (see "
        "run0/logs/hil.log and logs/caccd-*.out)"]


def test_the_host_leaves_its_captures_alone(tmp_path):
    records.write(stage({"experiment-2": failed()}), tmp_path / "stage.json")
    code, _text = finish_captures(tmp_path)
    assert code == 1
    assert records.read(Stage, tmp_path / "stage.json").scenarios["experiment-2"].captures == {}


class FakeDump:
    def __init__(self, *_a, **_k): ...
    def send_signal(self, _sig): ...
    def wait(self, _t): ...


@pytest.mark.parametrize("attempts", [1, 3])
def test_run_scenario_returns_the_failure_and_does_not_run_it_again(tmp_path, monkeypatch,
                                                                    attempts):
    """Through ``run_scenario`` itself, with the channels, candump and the bench replaced:
    the scenario's result is the failure, after one run, with its capture paths."""
    runs = []

    def bench(*_a, **_k):
        runs.append(1)
        raise ERROR

    monkeypatch.setattr(vcan_stage, "ensure_channels", lambda names: None)
    monkeypatch.setattr(vcan_stage.subprocess, "Popen", FakeDump)
    monkeypatch.setattr(vcan_stage.time, "sleep", lambda s: None)
    monkeypatch.setattr(vcan_stage, "run_bench", bench)
    r = vcan_stage.run_scenario("experiment-2", tmp_path, 12.0, attempts=attempts)
    assert runs == [1]
    assert r.problems == [f"the bench could not run it: {ERROR}"]
    assert r.attempt == 0 and r.discarded_runs == []
    assert set(r.capture_logs) == {"vcan1"}
