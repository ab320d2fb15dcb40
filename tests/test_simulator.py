"""The offline simulator reproduces the paper's Section III and IV behaviour."""

from __future__ import annotations

import numpy as np
import pytest

from cacc import records
from cacc.cli.main import main
from cacc.metrics import RunMetrics, result_metrics
from cacc.scenario import load_scenario
from cacc.sim import simulate


@pytest.fixture(scope="module")
def paper5():
    sc = load_scenario("paper-5")
    return simulate(sc, "predictor"), simulate(sc, "nominal")


def test_paper5_converges_to_leader_speed_and_desired_spacing(paper5):
    r, _ = paper5
    m = result_metrics(r)
    assert np.all(np.abs(r.v[-1] - 9.0) < 1e-3)
    for v in m.vehicles[1:]:
        assert abs(v.final_spacing_error) < 0.01


def test_paper5_does_not_amplify_down_the_string(paper5):
    r, _ = paper5
    m = result_metrics(r)
    assert all(d.ratio < 1.0 for d in m.accel_ratios)
    undershoot = 9.0 - r.v.min(axis=0)[1:]
    assert np.all(np.diff(undershoot) < 0)  # smaller overshoot further down
    assert all(v.speed_error_peak <= 1.0 + 1e-9 for v in m.vehicles)


def test_nominal_law_degrades(paper5):
    r, nominal = paper5
    mp, mn = result_metrics(r), result_metrics(nominal)
    for p, n in zip(mp.vehicles[2:], mn.vehicles[2:], strict=True):
        assert n.speed_error_l2 > 2 * p.speed_error_l2
    assert any(d.ratio > 1.5 for d in mn.accel_ratios)


def test_nominal_without_limits_is_string_unstable():
    r = simulate(load_scenario("paper-5"), "nominal", limited=False)
    ratios = [d.ratio for d in result_metrics(r).accel_ratios]
    assert all(x > 1.0 for x in ratios)


def test_simulation_is_deterministic():
    sc = load_scenario("experiment-2")
    a, b = simulate(sc), simulate(sc)
    np.testing.assert_array_equal(a.v, b.v)


STEP = 1.5  # m/s, the leader's speed steps in experiment-2


def test_experiment2_follows_without_speed_overshoot():
    """Paper Sec. IV: 'essentially no overshoot'. Measured: 0.023 m/s above the leader's
    4.5 m/s peak, 1.5 % of the step; bounded here at 3 %."""
    r = simulate(load_scenario("experiment-2"))
    v0, v1 = r.v[:, 0], r.v[:, 1]
    assert v1.max() - v0.max() <= 0.03 * STEP
    assert v0.min(initial=np.inf, where=r.t > 5) - v1.min(initial=np.inf, where=r.t > 5) \
        <= 0.03 * STEP
    assert abs(v1[-1] - 3.0) < 0.01
    assert np.nanmin(r.s[:, 1]) > 9.9  # never closer than standstill distance


def test_seeded_noise_is_reproducible_and_bounded():
    import dataclasses

    sc = load_scenario("paper-5")
    sc = dataclasses.replace(sc, noise=dataclasses.replace(sc.noise, seed=3, spacing=0.02,
                                                           speed=0.01, accel=0.02, v2v=0.01))
    a, b = simulate(sc), simulate(sc)
    np.testing.assert_array_equal(a.u, b.u)
    assert np.all(np.abs(a.v[-1] - 9.0) < 0.05)


def test_simulate_cli_writes_trajectories_and_metrics(tmp_path, capsys):
    assert main(["simulate", "--scenario", "paper-5", "--out", str(tmp_path),
                 "--no-plots"]) == 0
    m = records.read(RunMetrics, tmp_path / "metrics.json")  # read back through its type
    assert [v.id for v in m.vehicles] == [0, 1, 2, 3, 4]
    assert m.vehicles[0].final_spacing_error is None  # the leader has no spacing
    assert m.vehicles[1].final_spacing_error is not None and m.string_ratios
    lines = (tmp_path / "trajectories.csv").read_text().splitlines()
    assert lines[0].startswith("t,x0,v0,a0,u0,x1") and len(lines) == 3001


def test_unknown_scenario_is_one_clear_line(capsys):
    assert main(["simulate", "--scenario", "nope", "--out", "/tmp/x"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no such scenario" in err[0] and "paper-5" in err[0]
