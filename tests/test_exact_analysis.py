"""The exact sampled-data analysis (``cacc.exact``): it agrees with the simulator's measured
amplitude ratio, approaches the paper's Tustin figure where the paper's assumptions hold,
has the Magnitude matrix's spectral radius when the model is right, and is the gate."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from cacc.cli.main import main
from cacc.config import VehicleModel, load_config
from cacc.exact import Loop, closed_loop_matrix, g_exact, sup_exact
from cacc.gate import EXACT_STRING_TOLERANCE, assess
from cacc.scenario import load_scenario
from cacc.sim import simulate
from cacc.stability import (
    PairParams,
    g_discrete_magnitude,
    spectral_radius,
)

from .conftest import CONFIG

V = {i: load_config(CONFIG / f"vehicle{i}.yaml") for i in range(1, 5)}


def measured_ratio(tmp_path: Path, vehicle: int, w: float, amplitude: float = 0.2) -> float:
    """|V_i| / |V_{i-1}| in the simulator (no envelope) under a leader sine at w, fitted
    over the second half of a run long enough for the transient to go."""
    cfg = V[vehicle]
    duration = max(120.0, 12 * 2 * np.pi / w)
    doc = {"name": "sine", "duration": duration, "driver": {"engage": 0.0},
           "leader": {"tau": cfg.preceding.tau, "delay": cfg.seconds(cfg.preceding.delay_ticks),
                      "speed": 15.0, "profile": {"kind": "sine", "amplitude": amplitude,
                                                 "frequency": w, "start": 0.0}},
           "followers": [{"config": cfg.source, "speed": 15.0}]}
    path = tmp_path / f"sine-{vehicle}-{w}.yaml"
    path.write_text(yaml.safe_dump(doc))
    r = simulate(load_scenario(str(path)), limited=False)
    keep = r.t > duration / 2
    x = np.column_stack([np.cos(w * r.t[keep]), np.sin(w * r.t[keep]), np.ones(keep.sum())])
    amp = [float(np.hypot(*np.linalg.lstsq(x, r.v[keep, i], rcond=None)[0][:2]))
           for i in (0, 1)]
    return amp[1] / amp[0]


@pytest.mark.parametrize("vehicle", [1, 3])
@pytest.mark.parametrize("w", [0.3, 1.0, 2.5, 5.0])
def test_the_simulator_measures_the_exact_response(tmp_path, vehicle, w):
    exact = abs(g_exact(Loop.of(V[vehicle]), np.array([w]))[0])
    assert measured_ratio(tmp_path, vehicle, w) == pytest.approx(exact, rel=0.005)


def fine(cfg, ts: float):
    """The same vehicle sampled every ``ts``, with no V2V delay: the paper's setting."""
    return dataclasses.replace(
        cfg, ts=ts, comm_delay_ticks=0,
        ego=VehicleModel(cfg.ego.tau, round(cfg.seconds(cfg.ego.delay_ticks) / ts)),
        preceding=VehicleModel(cfg.preceding.tau,
                               round(cfg.seconds(cfg.preceding.delay_ticks) / ts)))


def test_the_exact_response_approaches_tustin_as_the_paper_assumes():
    w = np.array([0.5, 1.0, 2.0, 4.0])
    gaps = []
    for ts in (0.01, 0.001):
        cfg = fine(V[1], ts)
        exact = np.abs(g_exact(Loop.of(cfg), w))
        gaps.append(float(np.max(np.abs(exact - g_discrete_magnitude(PairParams.of(cfg), w)))))
    assert gaps[1] < gaps[0] / 5 and gaps[1] < 5e-4, gaps


@pytest.mark.parametrize("vehicle", [1, 2, 3, 4])
def test_with_the_right_model_the_spectral_radius_is_the_magnitude_matrixs(vehicle):
    cfg = V[vehicle]
    g = cfg.gains
    rho = np.max(np.abs(np.linalg.eigvals(closed_loop_matrix(Loop.of(cfg)))))
    assert rho == pytest.approx(spectral_radius(cfg.ego.tau, g.alpha, g.b, g.c, g.headway,
                                                cfg.ts), abs=1e-9)


def test_a_wrong_delay_moves_the_exact_loop_but_not_the_papers_figure():
    """The actuator 50 ms slower than the law assumes: the Magnitude matrix cannot see it."""
    cfg = V[1]
    right, late = Loop.of(cfg), dataclasses.replace(Loop.of(cfg),
                                                   delay_ticks=cfg.ego.delay_ticks + 5)
    rho = [np.max(np.abs(np.linalg.eigvals(closed_loop_matrix(x)))) for x in (right, late)]
    assert abs(rho[1] - rho[0]) > 1e-4
    assert sup_exact(late)[0] > sup_exact(right)[0]


def test_dc_gain_is_one_and_the_sup_is_at_least_that():
    for cfg in V.values():
        g0 = g_exact(Loop.of(cfg), np.array([1e-6]))[0]
        assert abs(g0) == pytest.approx(1.0, abs=1e-6)
        assert sup_exact(Loop.of(cfg))[0] >= 1.0


def test_the_gate_is_exact_and_says_by_how_much_vehicle_1_exceeds_one(capsys):
    r = assess(V[1], with_ts_limit=False)
    assert r.method == "exact" and r.tolerance == EXACT_STRING_TOLERANCE
    assert 1.0 < r.sup_gain < 1.0 + EXACT_STRING_TOLERANCE and r.string_stable
    assert r.tustin_sup_gain == pytest.approx(1.0, abs=1e-9)
    assert main(["analyze", "--exact"]) == 0
    out = capsys.readouterr().out
    assert "vehicle 1: sup |G| = 1.000051 with D_c, 5.1e-05 above 1" in out
    assert main(["analyze", "--exact", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["vehicle"] for r in rows] == [1, 2, 3, 4]
    assert all(r["sup_gain_exact_no_comm"] <= 1.0 + 1e-9 for r in rows)


def test_gains_beyond_the_gates_tolerance_are_refused():
    cfg = dataclasses.replace(V[1], gains=dataclasses.replace(V[1].gains, b=11.5))
    r = assess(cfg, with_ts_limit=False)
    assert r.sup_gain > 1.0 + EXACT_STRING_TOLERANCE and not r.string_stable
