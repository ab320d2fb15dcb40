"""The monitor over a real fault run's recording: a catalogue fault on the bench, its
recording replayed through the UI headless. The corrupted frames are counted against
their message, and the pane shows the mode change with the daemon's code. On the default
profile (our contract's CRC) and on the sedan's own frames (the car maker's checksum,
checked through the profile)."""

from __future__ import annotations

from pathlib import Path

import pytest

from cacc.scenario import load_scenario, scenario_dir

from .benchruns import clean_run
from .monitor_replay import replay_to_end

pytestmark = [pytest.mark.processes, pytest.mark.slow]

CASES = [  # (catalogue fault, the message it corrupts, the change the pane must show)
    ("radar-crc", "RADAR_TARGET", "CACC → SAFE_STOP  RADAR_INVALID"),
    ("sedan-esp-checksum", "ESP_STATUS", "CACC → SAFE_STOP  IMU_INVALID"),
]


@pytest.mark.parametrize(("fault", "message", "change"), CASES)
def test_a_fault_runs_recording_shows_its_bad_frames_and_its_coded_change(
        tmp_path_factory: pytest.TempPathFactory, fault: str, message: str,
        change: str) -> None:
    from cacc.monitor_app import MonitorApp, replay_source
    from cacc.monitor_text import COLUMNS
    from cacc.platoon_view import PlatoonView
    from cacc.recording import ReplayClock, merged

    path = scenario_dir() / "faults" / f"{fault}.yaml"
    sc = load_scenario(str(path))
    run, _report = clean_run(str(path), lambda a: tmp_path_factory.mktemp(f"{fault}-{a}"))
    logs = sorted((run.out / "logs").glob("vcan1*.log"))
    view = PlatoonView(["vcan1"], configs=[sc.followers[0].config])
    assert set(view.buses) == {p.stem for p in logs}  # the profile's every channel
    clock = ReplayClock(merged(logs), speed=1000.0)
    app = MonitorApp(view, replay_source(clock), clock)
    touched = fault_frames(run.out)

    def check(pane: str) -> None:
        assert f"vcan1  {change}" in pane, pane
        counts = app.view.vehicles["vcan1"].counts[message]
        assert sum(counts.bad.values()) == touched > 0, counts
        assert int(app.rows["vcan1"][COLUMNS.index("bad")]) >= touched

    replay_to_end(app, clock, check)


def fault_frames(out: Path) -> int:
    """Frames the HIL's injector corrupted, as its summary counts them."""
    from cacc_hil.hil_records import read_summary

    return sum(f.frames_touched for f in read_summary(out).faults)
