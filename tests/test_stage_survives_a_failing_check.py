"""A bench run whose report or checks raise fails its scenario with a line naming the error;
the VM stage goes on and writes ``stage.json`` (``vcan_stage.unjudged``). Before, a
``zip()`` of unequal lists in one check ended the whole stage in a traceback."""

from __future__ import annotations

from types import SimpleNamespace

from cacc import records
from cacc_hil.suites.stage_record import ScenarioResult, Stage
from cacc_hil.suites.vcan_stage import _verdict, finish_captures, unjudged

from .reporttools import stage


def crashed() -> ScenarioResult:
    run = SimpleNamespace(scenario=SimpleNamespace(name="paper-5", duration=20.0),
                          wall_seconds=301.234, time_scale=12.0)
    return unjudged(run, ValueError("zip() argument 2 is longer than argument 1"))  # type: ignore[arg-type]


def test_the_error_is_the_scenarios_problem_and_its_traceback_goes_to_stderr(capsys):
    r = crashed()
    assert r.problems == ["the stage's report or checks raised ValueError: zip() argument 2 "
                             "is longer than argument 1 (its traceback is on stderr)"]
    assert "ValueError: zip() argument 2" in capsys.readouterr().err
    assert not r.machine_spoiled and r.overloads == [] and r.platform_stalls == []


def test_the_verdict_fails_the_stage_and_names_it():
    code, text = _verdict(stage({"paper-5": crashed()}))
    assert code == 1
    assert text.splitlines()[:2] == [
        "paper-5: FAILED (301 s wall at 12x)",
        "  - the stage's report or checks raised ValueError: zip() argument 2 is longer than "
        "argument 1 (its traceback is on stderr)"]


def test_the_host_leaves_its_captures_alone(tmp_path):
    records.write(stage({"paper-5": crashed()}), tmp_path / "stage.json")
    code, _text = finish_captures(tmp_path)  # no capture_logs to read: it must not try
    assert code == 1
    assert records.read(Stage, tmp_path / "stage.json").scenarios["paper-5"].captures == {}
