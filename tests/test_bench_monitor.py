"""``cacc bench --monitor`` (``cacc_hil.bench_monitor``): paper-5 on the bench with the
monitor reading its buses, headless here. The run is as valid as without it (the same
acceptance checks), the monitor saw every vehicle reach CACC with no bad frame, and its
process's CPU is counted in the bench's figure as ``monitor``."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

from cacc.modes import Code, Mode
from cacc.platoon_view import PlatoonView
from cacc.scenario import load_scenario
from cacc_hil.bench_monitor import run_monitored, status_buses
from cacc_hil.platform.retry import until_valid
from cacc_hil.report import acceptance
from cacc_hil.report.judge import build_report
from cacc_hil.report.record import BenchReport
from cacc_hil.run import run_bench

from .benchruns import ATTEMPTS
from .monitor_replay import replay_to_end

pytestmark = [pytest.mark.processes, pytest.mark.slow]


def test_paper_5_under_the_monitor(tmp_path: Path):
    sc = load_scenario("paper-5")
    assert status_buses(sc) == ["vcan1", "vcan2", "vcan3", "vcan4"]

    def once(on_buses, say: io.StringIO) -> BenchReport:
        def attempt(k: int) -> BenchReport:
            run = run_bench("paper-5", tmp_path / f"run{k}", progress=None, on_buses=on_buses)
            return build_report(run)

        report, _discarded = until_valid(attempt, lambda r: not r.machine_spoiled, ATTEMPTS)
        return report

    report, _said, view = run_monitored(sc, once, headless=True)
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
    replay_the_recordings(sorted((tmp_path / f"run{len(list(tmp_path.glob('run*'))) - 1}"
                                  / "logs").glob("vcan*.log")), sc)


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
