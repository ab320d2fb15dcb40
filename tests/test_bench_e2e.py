"""The HIL bench end to end: real processes on the cross-process bus, bounded in time.

The thresholds are cacc_hil.report.acceptance's, which the real-SocketCAN stage applies too.

A virtual machine's CPUs can freeze for 50-100 ms, below anything the guest's scheduler
controls. The report tells such a platform stall apart from an overload; only a run in which
the machine froze is discarded and run again, and the test says so.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import can
import numpy as np
import pytest
import yaml

from cacc.contract import default_dbc_path
from cacc.errors import RecordError
from cacc.records import from_doc
from cacc.scenario import scenario_dir
from cacc_hil.report import acceptance
from cacc_hil.report.parse import load_bench
from cacc_hil.report.record import BenchReport
from cacc_hil.report.render import summary_text
from cacc_hil.world.dbw import DbwEvent
from caccd import rt

from .benchruns import clean_run

pytestmark = [pytest.mark.processes, pytest.mark.slow]



def gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


def test_paper5_passes_the_acceptance_checks(paper5):
    run, report = paper5
    assert acceptance.paper5(run, report) + acceptance.overloads(report) == []


def test_paper5_daemons_spoke_sd_notify_as_systemd_expects(paper5):
    run, report = paper5
    assert acceptance.processes(run, report) == []
    for w in report.sd_notify.values():
        assert w.watchdog_pings >= 2 * report.metrics.duration  # every 0.5 s


def test_paper5_every_process_exited_cleanly(paper5):
    run, report = paper5
    assert report.all_processes_exited
    for p in run.procs:
        assert p.exit_code == 0 and not p.killed, p.name
        assert gone(p.popen.pid), p.name
    assert all(c == 0 for c in run.server_exit_codes)


def test_recorded_logs_read_with_python_can_and_cantools(paper5):
    run, _report = paper5
    log = run.logs[0]
    frames = list(can.LogReader(str(log)))
    assert len(frames) > 10_000
    exe = [sys.executable, "-m", "cantools"]
    out = subprocess.run([*exe, "decode", "--single-line", str(default_dbc_path())],
                         input=log.read_text(), capture_output=True, text=True,
                         check=True).stdout
    assert "ACC_SETPOINT(" in out and "RADAR_TARGET(" in out and "V2V_IN(" in out


def test_paper5_held_the_cpus_out_of_deep_idle_states_and_says_so(paper5):
    _run, report = paper5  # cacc bench's default: cpu_dma_latency 0, where permitted
    first = summary_text(report).splitlines()[0]
    if os.access(rt.DMA_LATENCY, os.W_OK):
        assert (report.cpu_dma_latency, report.cpu_dma_latency_note) == (0, "held")
        assert "cpu_dma_latency 0 us" in first
    else:
        assert report.cpu_dma_latency is None
        assert report.cpu_dma_latency_note.startswith("refused")
        assert "cpu_dma_latency refused" in first


def test_paper5_every_process_locked_its_memory_and_the_report_says_so(paper5):
    """The daemons, the HIL and the relay each lock what they touch (mlockall) once started,
    and log it; as root every lock is granted."""
    run, report = paper5
    names = [p.name for p in run.procs] + (["relay"] if run.interface == "cacc-relay" else [])
    assert sorted(report.memory_locked) == sorted(names) and "hil" in names
    assert None not in report.memory_locked.values(), report.memory_locked
    if os.geteuid() == 0:
        assert set(report.memory_locked.values()) == {"granted"}, report.memory_locked
        assert "Memory locked: granted in every process." in (run.out / "report.md").read_text()


def test_frames_are_accounted_for(paper5):
    _run, report = paper5
    assert acceptance.frames(report) == []


def test_experiment2_follows_the_steps_without_overshoot(experiment2):
    run, report = experiment2
    assert acceptance.check(run, report) == []


def test_killed_daemon_makes_the_drive_by_wire_coast_then_brake(tmp_path):
    doc = yaml.safe_load((scenario_dir() / "experiment-2.yaml").read_text())
    doc["name"] = "kill"
    doc["duration"] = 11.0
    doc["followers"][0]["config"] = str(scenario_dir().parent / "vehicle1.yaml")
    path = tmp_path / "kill.yaml"
    path.write_text(yaml.safe_dump(doc))
    killed_at: list[float] = []

    def kill(run) -> None:
        run.daemon(1).popen.send_signal(signal.SIGKILL)
        killed_at.append(6.0)

    run, report = clean_run(str(path), lambda a: tmp_path / f"out-{a}", {6.0: kill})
    events = [(e.t, e.code) for e in report.hil.dbw_events if e.vehicle == 1]
    stale = [t for t, c in events if c == DbwEvent.FALLBACK_STALE]
    braking = [t for t, c in events if c == DbwEvent.FALLBACK_BRAKING]
    assert killed_at and stale and braking, events
    sc_hil = 0.05  # s, setpoint_timeout
    assert 6.0 <= stale[0] <= 6.0 + 0.5 + sc_hil  # the kill lands within 0.5 s of t = 6
    assert braking[0] - stale[0] == pytest.approx(0.5, abs=0.02)  # coast_time
    bench = load_bench(run)
    assert bench.v[-1, 1] == 0.0  # stopped, and held by the brakes
    assert np.nanmin(bench.s[:, 1]) > 9.9
    assert run.daemon(1).exit_code == -signal.SIGKILL
    assert all(gone(p.popen.pid) for p in run.procs)


def test_report_json_is_the_report_record_with_its_schema(paper5):
    """report.json reads back, through the record's type, as the report the run built."""
    run, report = paper5
    doc = json.loads((run.out / "report.json").read_text())
    assert doc["schema"] == "bench-report/2"
    assert from_doc(BenchReport, doc, "report.json") == report


@pytest.mark.parametrize(("old", "new"), [
    ("lock_memory", "memory_lock"),  # inside each daemon's table
    ("late_in_freezes", "late_frozen"),  # inside the HIL's deadline
])
def test_report_json_with_a_renamed_table_field_fails_its_reader_in_one_line(paper5, old,
                                                                              new):
    run, _report = paper5
    doc = json.loads((run.out / "report.json").read_text().replace(f'"{old}"', f'"{new}"'))
    with pytest.raises(RecordError) as err:
        from_doc(BenchReport, doc, "report.json")
    text = str(err.value)
    assert "\n" not in text and "report.json" in text and old in text and new in text
