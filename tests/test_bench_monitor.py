"""``cacc bench --monitor`` (``cacc_hil.bench_monitor``): paper-5 on the bench with the
monitor reading its buses, headless here (``monitored_paper5``, the same run every paper-5
bench test judges). The run is as valid as without it (the same acceptance checks), the
monitor saw every vehicle reach CACC with no bad frame, and its process's CPU is counted in
the bench's figure as ``monitor``."""

from __future__ import annotations

from pathlib import Path

import pytest

from cacc.modes import Code, Mode
from cacc.platoon_view import PlatoonView
from cacc.scenario import load_scenario
from cacc_hil.bench_monitor import status_buses
from cacc_hil.report import acceptance

from .monitor_replay import replay_to_end

pytestmark = [pytest.mark.processes, pytest.mark.slow]


def test_paper_5_under_the_monitor(monitored_paper5):
    run, report, view = monitored_paper5
    sc = load_scenario("paper-5")
    assert status_buses(sc) == ["vcan1", "vcan2", "vcan3", "vcan4"]
    assert not report.machine_spoiled
    assert acceptance.overloads(report) == []
    assert report.all_processes_exited
    assert report.load is not None and report.load.cpu_seconds.get("monitor", 0.0) > 0.0
    for name in view.channels:
        v = view.vehicles[name]
        assert any(c.vehicle == name and c.new is Mode.CACC and c.code is Code.DRIVER_ENGAGE
                   for c in view.changes), name  # the daemon's code, from CACC_MODE_CHANGE
        assert all(not c.bad for c in v.counts.values()), (name, v.counts)
        assert v.counts["CACC_STATUS"].frames > 2000, name
        assert v.desired_spacing() is not None, name  # the scenario's configs, given
    replay_the_recordings(sorted(run.logs), sc)


def replay_the_recordings(logs: list[Path], sc) -> None:  # type: ignore[no-untyped-def]
    """The run's recordings through the UI headless, as `cacc monitor --log` shows them."""
    from cacc.monitor_app import MonitorApp, replay_source
    from cacc.recording import ReplayClock, merged

    assert [p.stem for p in logs] == ["vcan1", "vcan2", "vcan3", "vcan4"]
    clock = ReplayClock(merged(logs), speed=1000.0)
    app = MonitorApp(PlatoonView([p.stem for p in logs],
                                 configs=[f.config for f in sc.followers]),
                     replay_source(clock), clock)

    def check(pane: str) -> None:
        for name in ("vcan1", "vcan2", "vcan3", "vcan4"):
            last = [c for c in app.view.changes if c.vehicle == name][-1]
            assert app.rows[name][1] == last.new.name  # the row holds the last change
            assert f"{name}  STANDBY → CACC  DRIVER_ENGAGE" in pane, pane

    replay_to_end(app, clock, check)
