"""A fallback in the middle of the platoon (mid-platoon-fallback: paper-5 with vehicle 2's
V2V lost for 5 s): vehicle 2 alone falls back to ACC and returns, vehicles 3 and 4 stay in
CACC, and the report gives their acceleration ratios beside the offline simulation's,
which has no fault. On the default profile and on the sedan's own frames."""

from __future__ import annotations

import pytest

from cacc_hil.report import acceptance
from cacc_hil.report.record import BenchReport
from cacc_hil.run import BenchRun

pytestmark = [pytest.mark.processes, pytest.mark.slow]

Run = tuple[BenchRun, BenchReport]


@pytest.fixture(scope="module", params=["default", "sedan"])
def fallback_run(request: pytest.FixtureRequest, bench_pool) -> Run:  # type: ignore[no-untyped-def]
    return bench_pool.get(f"mid-fallback-{request.param}")  # type: ignore[no-any-return]


def test_only_vehicle_2_falls_back_and_it_returns(fallback_run: Run) -> None:
    run, report = fallback_run
    modes = {name: [m.to for m in d.mode_changes] for name, d in report.daemons.items()}
    assert modes["vcan2"][:4] == ["STANDBY", "CACC", "ACC_FALLBACK", "CACC"], modes
    for name in ("vcan1", "vcan3", "vcan4"):
        assert modes[name][:2] == ["STANDBY", "CACC"]
        assert not {"ACC_FALLBACK", "SAFE_STOP"} & set(modes[name]), (name, modes[name])
    assert acceptance.overloads(report) + acceptance.processes(run, report) == []


def test_the_report_gives_vehicles_3_and_4_beside_the_undisturbed_run(fallback_run: Run
                                                                      ) -> None:
    run, report = fallback_run
    bench = {r.id: r.ratio for r in report.metrics.accel_ratios}
    offline = {r.id: r.ratio for r in report.simulation_metrics.accel_ratios}
    assert {3, 4} <= bench.keys() & offline.keys()
    text = (run.out / "report.md").read_text()
    for i in (3, 4):
        assert f"{i}: {bench[i]:.3f}" in text and f"{i}: {offline[i]:.3f}" in text
    assert "offline (no faults, no traffic)" in text
    # behind a predecessor on ACC, CACC still attenuates: no follower amplifies
    assert bench[3] < 1.0 and bench[4] < 1.0, bench
