"""The daemon's event lines that other processes read are typed records (``caccd.events``):
written through their type, parsed once into it (the reason as a ``Code``), and a line that
is not what the reader knows (a renamed or missing field, another log schema, an unknown
code) fails in one line naming the file and line, instead of reading as absent."""

from __future__ import annotations

from pathlib import Path

import pytest

from cacc.errors import RecordError
from cacc.modes import Code
from cacc_hil.report.parse import daemon_log
from cacc_hil.report.tables import OverrunAt
from caccd import events, logs
from caccd.events import ModeChanged, Overrun, Realtime, Running, TargetChanged, TickSummary

EXAMPLES = [
    Running(2, 0.01, "vcan2"),
    ModeChanged(120, "STANDBY", "CACC", "driver engaged", Code.DRIVER_ENGAGE, 1766530000.125,
                5.25),
    ModeChanged(3, "OFF", "STANDBY", "inputs valid", Code.INPUTS_VALID, 1766530000.5),
    Overrun(400, 2, 12.5, 1766530004.25),
    TickSummary(500, "CACC", 0.25, 0.5, 1.5, 0.125, 2, 1, 1000, 0, 60, 0, 0.75, 1.25, 0.5,
                0.75, {"radar_target_age_ms": "3.5", "wheel_speed_bad": "2"}),
    Realtime("SCHED_FIFO", "refused", {"priority": "50", "reason": "Operation not permitted"}),
    TargetChanged(700, 1, 100, 13.25, Code.TARGET_CUT_IN, 1766530007.5),
]


def as_line(ev: events.Event) -> str:
    return logs.line(level="INFO", event=ev.EVENT, **logs.record_fields(ev))


@pytest.mark.parametrize("ev", EXAMPLES, ids=lambda e: type(e).__name__)
def test_an_event_reads_back_as_the_record_it_was_written_from(ev):
    assert events.read(as_line(ev)) == ev


def test_the_reason_is_read_as_its_code():
    ev = events.read(as_line(EXAMPLES[1]))
    assert isinstance(ev, ModeChanged) and ev.code is Code.DRIVER_ENGAGE


def test_a_line_of_an_untyped_event_is_text():
    assert events.read('level=INFO event=stopping reason="SIGTERM"') is None


@pytest.mark.parametrize(("line", "said"), [
    (as_line(EXAMPLES[1]).replace(" previous=", " prev="),
     "event=mode: fields missing previous; unknown prev"),
    (as_line(EXAMPLES[3]).replace(" missed=2", ""), "event=overrun: fields missing missed"),
    (as_line(EXAMPLES[1]).replace("DRIVER_ENGAGE", "DRIVER_ENGAGED"),
     "code: 'DRIVER_ENGAGED' is not a Code"),
    (as_line(EXAMPLES[4]).replace("overruns=2", "overruns=two"),
     "overruns: 'two' is not a int"),
])
def test_a_line_the_reader_does_not_know_fails_in_one_line(line, said):
    with pytest.raises(RecordError) as err:
        events.read(line, "caccd-vcan1.out:7")
    assert said in str(err.value) and "caccd-vcan1.out:7" in str(err.value)
    assert "\n" not in str(err.value)


def write_log(tmp_path: Path, lines: list[str]) -> Path:
    path = tmp_path / "caccd-vcan1.out"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_the_report_reads_a_daemon_log_through_the_records(tmp_path):
    d = daemon_log(write_log(tmp_path, [as_line(e) for e in EXAMPLES]))
    assert [m.code for m in d.mode_changes] == ["DRIVER_ENGAGE", "INPUTS_VALID"]
    assert d.overruns_at == [OverrunAt(1766530004.25, 2)]
    assert (d.late_max_ms, d.sent) == (1.5, 1000)


@pytest.mark.parametrize(("change", "said"), [
    (lambda s: s.replace(" previous=", " from="), "fields missing previous; unknown from"),
    (lambda s: s.replace("schema=caccd-log/1", "schema=caccd-log/2"),
     "log schema 'caccd-log/2', this reader knows 'caccd-log/1'"),
])
def test_the_report_fails_loudly_on_a_log_another_daemon_wrote(tmp_path, change, said):
    """A field renamed on the daemon's side: the report says so, it does not read the mode
    changes as none."""
    path = write_log(tmp_path, [change(as_line(e)) for e in EXAMPLES])
    with pytest.raises(RecordError, match=said) as err:
        daemon_log(path)
    assert f"{path}:" in str(err.value)
