"""The benchmarks' results are records (``bench/result_records.py``): ``bench/run_all.py
--table-only`` builds BENCHMARKS.md from the committed results of a short run of every
benchmark (``tests/data/bench-results``), and a result whose producer renamed a field, or
that another version wrote, stops the table with one line naming the file and the field,
instead of a table that guesses."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from .benchtools import tool

DATA = Path(__file__).parent / "data" / "bench-results"


@pytest.fixture
def run_all(tmp_path, monkeypatch):
    mod = tool("run_all")
    results = tmp_path / "results"
    shutil.copytree(DATA, results)
    monkeypatch.setattr(mod, "RESULTS", results)
    monkeypatch.setattr(mod, "ROOT", tmp_path)
    monkeypatch.setattr(mod, "TABLE_ONLY", True)
    return mod


def test_the_table_is_built_from_the_records(run_all, tmp_path):
    assert run_all.main() == 0
    table = (tmp_path / "BENCHMARKS.md").read_text()
    for figure in ("Predictor step: naive eq. (8) / precomputed gains",
                   "Wake lateness, timerfd, SCHED_FIFO + 2 busy",
                   "Whole bench CPU during paper-5", "One caccd at 100 Hz",
                   "Simulator, paper-5", "cacc tune, slowest shipped vehicle",
                   "Longest platoon at real time with zero missed ticks",
                   "Object radar cycle, 64 objects"):
        assert f"| {figure}" in table
    # the scale table as scale.py prints it, not JSON lines
    assert "  N  missed  late p99" in table and '{"followers"' not in table
    latest = json.loads((tmp_path / "results" / "latest.json").read_text())
    assert latest["schema"] == "bench-table/1" and len(latest["rows"]) >= 20


@pytest.mark.parametrize(("file", "old", "new"), [
    ("footprint.json", "cpu_share_percent", "cpu_percent"),
    ("scale.json", "missed_ticks", "ticks_missed"),  # inside a nested row
    ("headroom.json", "wake_floor_busy", "busy_floor"),
    ("control_step.json", "tick_us", "ticks"),
])
def test_a_field_renamed_by_its_producer_stops_the_table_in_one_line(run_all, capsys, file,
                                                                     old, new):
    path = run_all.RESULTS / file
    path.write_text(path.read_text().replace(f'"{old}"', f'"{new}"'))
    assert run_all.main() == 1
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and file in err and old in err and new in err


def test_a_result_of_another_version_says_so(run_all, capsys):
    path = run_all.RESULTS / "offline.json"
    path.write_text(path.read_text().replace('"bench-offline/1"', '"bench-offline/0"'))
    assert run_all.main() == 1
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "bench-offline/0" in err and "bench-offline/1" in err
