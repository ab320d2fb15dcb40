"""Vehicle and string stability, cross-checked three ways."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from cacc.cli.main import main
from cacc.config import load_config
from cacc.gate import assess
from cacc.scenario import load_scenario
from cacc.sim import simulate
from cacc.stability import (
    PairParams,
    g_continuous,
    g_discrete_magnitude,
    g_hat,
    spectral_radius,
    sup_gain,
    sup_gain_grid,
    ts_limit,
    tustin_coefficients,
)

from .conftest import CONFIG

V1 = load_config(CONFIG / "vehicle1.yaml")


def test_vehicle_1_matches_the_paper():
    r = assess(V1)
    assert r.spectral_radius < 1.0
    assert 1.6 < r.ts_limit < 1.67  # "vehicle stability is preserved for Ts < 1.67"
    g = V1.gains
    assert spectral_radius(V1.ego.tau, g.alpha, g.b, g.c, g.headway, r.ts_limit - 1e-3) < 1
    assert spectral_radius(V1.ego.tau, g.alpha, g.b, g.c, g.headway, r.ts_limit + 1e-3) > 1


def test_all_shipped_configs_are_stable(vehicle_configs):
    for path in vehicle_configs:
        r = assess(load_config(path))
        assert r.vehicle_stable and r.string_stable, (path, r)


@pytest.mark.parametrize(
    "change,vehicle_ok,string_ok",
    [({"b": 11.5}, True, False),  # below the Fig. 2 boundary at alpha = 7.5
     ({"alpha": 0.5, "b": 0.5}, True, False)],
)
def test_broken_gains_are_reported(change, vehicle_ok, string_ok):
    cfg = dataclasses.replace(V1, gains=dataclasses.replace(V1.gains, **change))
    r = assess(cfg)
    assert (r.vehicle_stable, r.string_stable) == (vehicle_ok, string_ok)


def test_too_long_sampling_period_is_vehicle_unstable():
    cfg = dataclasses.replace(V1, ts=1.7)
    assert not assess(cfg).vehicle_stable


def test_tustin_coefficients_equal_substitution_into_g_hat():
    p = PairParams.of(load_config(CONFIG / "vehicle3.yaml"))
    w = np.linspace(0.01, 200.0, 500)
    z = np.exp(1j * w * p.ts)
    s = 2 / p.ts * (z - 1) / (z + 1)
    direct = np.abs(g_hat(p, s) * np.exp((p.delay - p.prev_delay) * s))  # |z^-l| = 1
    np.testing.assert_allclose(g_discrete_magnitude(p, w), direct, rtol=1e-9)


def test_dc_gain_is_one():
    """Both sums are 8 alpha tau Ts^3 ~ 4e-6 out of terms ~ 1: rounding leaves ~1e-11."""
    f, g = tustin_coefficients(PairParams.of(V1))
    assert sum(f) / sum(g) == pytest.approx(1.0, rel=1e-9)


@pytest.mark.parametrize("vehicle", [1, 2, 3, 4])
def test_discrete_agrees_with_continuous(vehicle):
    """Tustin warps frequency; below 5 rad/s the two agree within 1e-3."""
    p = PairParams.of(load_config(CONFIG / f"vehicle{vehicle}.yaml"))
    w = np.linspace(0.0, 5.0, 400)
    np.testing.assert_allclose(g_discrete_magnitude(p, w), np.abs(g_continuous(p, w)),
                               atol=1e-3)
    sup_c = float(np.max(np.abs(g_continuous(p, np.linspace(0, 300, 30000)))))
    assert sup_gain(p)[0] == pytest.approx(sup_c, abs=1e-6)


def sine_ratio(vehicle: int, w: float, with_comm_delay: bool) -> tuple[float, float]:
    sc = load_scenario("paper-5")
    settle = 30.0
    ticks = round((settle + 4 * 2 * np.pi / w) / sc.ts)
    t = np.arange(ticks) * sc.ts
    fol = tuple(
        dataclasses.replace(
            f, speed=10.0, spacing=f.config.gains.headway * 10 + f.config.gains.standstill,
            config=f.config if with_comm_delay
            else dataclasses.replace(f.config, comm_delay_ticks=0))
        for f in sc.followers)
    leader = dataclasses.replace(sc.leader, speed=10.0, commands=0.2 * w * np.cos(w * t))
    r = simulate(dataclasses.replace(sc, ticks=ticks, followers=fol, leader=leader),
                 limited=False)
    n0 = int(settle / sc.ts)

    def amp(x):
        return (x[n0:].max() - x[n0:].min()) / 2

    p = PairParams.of(sc.followers[vehicle - 1].config)
    return amp(r.v[:, vehicle]) / amp(r.v[:, vehicle - 1]), float(
        g_discrete_magnitude(p, np.array([w]))[0])


@pytest.mark.slow
@pytest.mark.parametrize("w", [0.5, 2.0])
def test_simulated_amplification_agrees_with_g(w):
    """Without V2V latency the sampled closed loop matches G_i within 1 %; G_i (like the
    paper's G^_i) leaves out D_c, which adds up to a few per cent of gain: within 5 %."""
    for vehicle in (1, 2, 3, 4):
        measured, predicted = sine_ratio(vehicle, w, with_comm_delay=False)
        assert measured == pytest.approx(predicted, rel=0.01)
        measured_c, _ = sine_ratio(vehicle, w, with_comm_delay=True)
        assert measured_c == pytest.approx(predicted, rel=0.05)
        assert measured_c >= measured - 1e-6


def test_grid_sweep_matches_pointwise():
    p = PairParams.of(V1)
    alpha, b = np.array([5.0, 7.5]), np.array([10.0, 12.5, 20.0])
    grid = sup_gain_grid(p, alpha, b)
    for i, a in enumerate(alpha):
        for j, bb in enumerate(b):
            assert grid[i, j] == pytest.approx(
                sup_gain(dataclasses.replace(p, alpha=a, b=bb))[0], abs=1e-6)


def test_ts_limit_is_infinite_when_never_crossed():
    assert ts_limit(0.067, 7.5, 12.5, 0.0, 1.0, scan_max=1.0) == float("inf")


def test_analyze_json_cli(capsys):
    assert main(["analyze", str(CONFIG / "vehicle1.yaml"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("spectral_radius", "ts_limit", "sup_gain", "peak_omega", "vehicle_stable",
                "string_stable"):
        assert key in out
    assert out["spectral_radius"] < 1 and out["vehicle_stable"] and out["string_stable"]


def test_analyze_cli_fails_on_unstable_config(tmp_path, capsys):
    text = (CONFIG / "vehicle1.yaml").read_text().replace("b: 12.5", "b: 11.0")
    p = tmp_path / "v.yaml"
    p.write_text(text)
    assert main(["analyze", str(p)]) == 1
    assert "string stable: FAIL" in capsys.readouterr().out


@pytest.mark.slow
def test_analyze_plots(tmp_path):
    assert main(["analyze", "--plots", str(tmp_path)]) == 0
    for name in ("fig2_string_stability.png", "fig3_spectral_radius.png", "fig4_paper5.png"):
        assert (tmp_path / name).stat().st_size > 20_000
