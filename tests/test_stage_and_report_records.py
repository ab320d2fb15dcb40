"""stage.json and report.json are records (``suites.stage_record.Stage``,
``report.record.BenchReport``: its rename test is in test_bench_e2e) down to their tables:
a field the producer renamed, at the top or deep inside a table, fails the reader in one
line that names the file and the field; another version fails on its schema."""

from __future__ import annotations

import json

import pytest

from cacc import records
from cacc.errors import RecordError
from cacc_hil.platform.pace import Pace
from cacc_hil.report.tables import Slip, SlipLoad
from cacc_hil.suites.stage_record import Stage, TickFigures
from cacc_hil.suites.vcan_stage import finish_captures

from .reporttools import scenario_result, stage

STALL = Slip("sensor frames on vcan1", 4.2, 61.0, True, "machine froze",
             SlipLoad(0.4, None, 0.5, 0.0, 0))


@pytest.fixture
def written(tmp_path):
    r = scenario_result(platform_stalls=[STALL], pace=Pace(700.0, 700.0, 12.0, 12.0, False),
                        tick={"vcan1": TickFigures(0.1, 0.3, 0.9, 0.2, 0)})
    path = tmp_path / "stage.json"
    records.write(stage({"paper-5": r}), path)
    return path


def test_the_stage_reads_back_as_it_was_written(written):
    doc = records.read(Stage, written)
    r = doc.scenarios["paper-5"]
    assert r.platform_stalls == [STALL] and r.pace is not None and r.pace.rate == 700.0
    assert r.tick["vcan1"].late_p99_ms == 0.3


@pytest.mark.parametrize(("old", "new"), [
    ("raw_can_socket_without_capabilities", "raw_socket"),  # top level
    ("machine_spoiled", "spoiled"),  # a scenario's field
    ("major_faults", "faults"),  # inside a slip's load, inside a list, inside a scenario
    ("late_p99_ms", "wake_p99_ms"),  # inside a mapping of tick figures
])
def test_a_renamed_field_fails_the_host_in_one_line(written, old, new):
    written.write_text(written.read_text().replace(f'"{old}"', f'"{new}"'))
    with pytest.raises(RecordError) as err:
        finish_captures(written.parent)
    text = str(err.value)
    assert "\n" not in text and "stage.json" in text and old in text and new in text


def test_another_version_of_the_stage_says_so(written):
    doc = json.loads(written.read_text())
    doc["schema"] = "vcan-stage/0"
    written.write_text(json.dumps(doc))
    with pytest.raises(RecordError, match=r"vcan-stage/0.*vcan-stage/1"):
        finish_captures(written.parent)
