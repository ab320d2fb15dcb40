"""hil.json is one typed record (``cacc_hil.hil_records.HilSummary``): the HIL writes it through
the type, every consumer reads it through the same type, and a record that is not the one
the reader knows (another version, a renamed, missing or extra field, a wrong type) fails in
one line naming what and where, instead of reading as absent."""

from __future__ import annotations

import ast
import json
import uuid
from pathlib import Path

import can
import pytest

from cacc.errors import RecordError
from cacc.records import to_doc
from cacc.scenario import load_scenario
from cacc_hil import hil_records
from cacc_hil.hil import Hil
from cacc_hil.hil_records import HilSummary, read_summary

ROOT = Path(__file__).resolve().parents[1]
# every module that reads a HIL run's hil.json
CONSUMERS = ["hil/cacc_hil/report/judge.py", "hil/cacc_hil/suites/catalogue.py",
             "hil/cacc_hil/suites/vcan_stage.py", "bench/soak.py"]


@pytest.fixture
def written(tmp_path: Path) -> Path:
    """hil.json as the HIL writes it, from a real (not started) HIL on virtual buses."""
    sc = load_scenario("paper-5")
    buses = [can.Bus(interface="virtual", channel=f"s-{uuid.uuid4().hex}")
             for _ in sc.followers]
    try:
        Hil(sc, buses).write(tmp_path)
    finally:
        for b in buses:
            b.shutdown()
    return tmp_path


def edit(out: Path, change) -> None:  # type: ignore[no-untyped-def]
    path = out / hil_records.NAME
    doc = json.loads(path.read_text())
    change(doc)
    path.write_text(json.dumps(doc))


def test_what_the_hil_writes_reads_back_as_the_same_record(written):
    record = read_summary(written)
    assert isinstance(record, HilSummary) and record.scenario == "paper-5"
    assert len(record.frames) == 4 and record.frames[3].vehicle == 4
    assert to_doc(record) == json.loads((written / hil_records.NAME).read_text())


def rename(doc: dict, at: list[str], old: str, new: str) -> None:
    for key in at:
        doc = doc[key]
    doc[new] = doc.pop(old)


@pytest.mark.parametrize(("change", "said"), [
    (lambda d: rename(d, ["deadline"], "late_slots", "late_slot"),
     "SlotDeadline: fields missing late_slots; unknown late_slot"),
    (lambda d: rename(d, [], "dbw_events", "drive_by_wire_events"),
     "HilSummary: fields missing dbw_events; unknown drive_by_wire_events"),
    (lambda d: d["frames"][0].pop("sent"), "ChannelCounts: fields missing sent"),
    (lambda d: d.update(schema="hil/2"), "schema 'hil/2', this reader knows 'hil/1'"),
    (lambda d: d.pop("schema"), "schema None"),
    (lambda d: d.update(complete="yes"), "HilSummary.complete: expected bool"),
])
def test_a_record_the_reader_does_not_know_fails_in_one_line(written, change, said):
    edit(written, change)
    with pytest.raises(RecordError) as err:
        read_summary(written)
    line = str(err.value)
    assert said in line and str(written / hil_records.NAME) in line and "\n" not in line


@pytest.mark.parametrize("path", CONSUMERS)
def test_every_consumer_reads_hil_json_through_the_record(path):
    """No consumer opens hil.json itself and reads it by key: each goes through
    ``read_summary``, so the failure above is every consumer's."""
    source = (ROOT / path).read_text()
    assert '"hil.json"' not in source
    names = {a.name for n in ast.walk(ast.parse(source)) if isinstance(n, ast.ImportFrom)
             and n.module == "cacc_hil.hil_records" for a in n.names}
    assert "read_summary" in names
