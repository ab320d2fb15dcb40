"""``cacc tune``: the recommended gains are vehicle stable, settle, and keep the exact
string-stability test within the gate's tolerance for every actuator delay and lag their
margin claims (checked one by one on the exact loop, not on the tuner's own grid), and are
never worse than the config's own gains."""

from __future__ import annotations

import dataclasses
import json
import shutil

import numpy as np
import pytest

from cacc.cli.main import main
from cacc.config import load_config
from cacc.control import law_params
from cacc.exact import Loop, closed_loop_matrix, sup_exact
from cacc.gate import EXACT_STRING_TOLERANCE
from cacc.tuning import EPS_MAX, TAU_FACTORS, _Grid, settling_radius, tune

from .conftest import CONFIG


def loop_with(cfg, c, tau_factor=1.0, delay_ticks=None) -> Loop:
    law = dataclasses.replace(law_params(cfg), alpha=c.alpha, b=c.b, c=c.c)
    return dataclasses.replace(Loop.of(cfg), law=law, tau=cfg.ego.tau * tau_factor,
                               delay_ticks=cfg.ego.delay_ticks if delay_ticks is None
                               else delay_ticks)


@pytest.fixture(scope="module", params=[1, 2, 3, 4])
def tuned(request):
    cfg = load_config(CONFIG / f"vehicle{request.param}.yaml")
    return cfg, tune(cfg)


def test_the_margin_holds_on_the_exact_loop(tuned):
    cfg, r = tuned
    best = r.best
    assert best.margin_ticks >= 0
    d0 = cfg.ego.delay_ticks
    for eps in range(best.margin_ticks + 1):
        for d in {max(0, d0 - eps), d0 + eps}:
            for f in TAU_FACTORS:
                loop = loop_with(cfg, best, float(f), d)
                assert sup_exact(loop)[0] <= 1.0 + EXACT_STRING_TOLERANCE, (eps, d, f)
                assert np.max(np.abs(np.linalg.eigvals(closed_loop_matrix(loop)))) < 1.0


def test_the_margin_is_the_largest(tuned):
    """One tick more and some plant of the spread breaks the gate. Where the margin reached
    the search's cap (vehicles 1 and 4), the search runs again with a cap that it does not
    reach, so that the claim is checked for every vehicle."""
    cfg, r = tuned
    cap = EPS_MAX
    while r.best.margin_ticks >= cap:
        assert cap < 8 * EPS_MAX, f"no delay within {cap} ticks breaks {r.best}"
        cap *= 2
        r = tune(cfg, eps_max=cap)
    eps = r.best.margin_ticks + 1
    d0 = cfg.ego.delay_ticks
    worst = max(sup_exact(loop_with(cfg, r.best, float(f), d))[0]
                for d in {max(0, d0 - eps), d0 + eps} for f in TAU_FACTORS)
    assert worst > 1.0 + EXACT_STRING_TOLERANCE


def test_the_recommendation_settles_and_is_no_worse_than_the_config(tuned):
    cfg, r = tuned
    assert r.best.spectral_radius <= settling_radius(cfg.ts)
    assert (r.best.margin_ticks, -round(r.best.sup_gain, 6)) >= (
        r.given.margin_ticks, -round(r.given.sup_gain, 6))


def test_the_grids_response_is_the_exact_one():
    cfg = load_config(CONFIG / "vehicle2.yaml")
    a, b, c = np.array([7.5, 3.0]), np.array([12.5, 9.0]), np.array([0.0, 0.3])
    grid = _Grid(cfg, a, b, c)
    sups = grid.sup(cfg.ego.tau * 1.2, cfg.ego.delay_ticks + 3, np.arange(2))
    for n in range(2):
        cand = type("C", (), {"alpha": a[n], "b": b[n], "c": c[n]})
        loop = loop_with(cfg, cand, 1.2, cfg.ego.delay_ticks + 3)
        assert sups[n] == pytest.approx(sup_exact(loop)[0], abs=2e-4)


def test_vehicle_1s_recommendation_is_strictly_string_stable_with_d_c():
    cfg = load_config(CONFIG / "vehicle1.yaml")
    r = tune(cfg)
    assert r.given.sup_gain > 1.0 + 1e-6  # the paper's tuning, once D_c is counted
    assert r.best.sup_gain <= 1.0 + 1e-9


def test_the_cli_writes_the_gains_and_the_config_checks(tmp_path, capsys):
    cfg = tmp_path / "vehicle2.yaml"
    shutil.copy(CONFIG / "vehicle2.yaml", cfg)
    before = cfg.read_text()
    assert main(["tune", str(cfg), "--json", "--write", "--plot", str(tmp_path / "fig")]) == 0
    d = json.loads(capsys.readouterr().out)
    rec = d["recommended"]
    gains = load_config(cfg).gains
    assert (gains.alpha, gains.b, gains.c) == (rec["alpha"], rec["b"], rec["c"])
    kept = [ln.split("#", 1)[1] for ln in before.splitlines() if "#" in ln]
    assert kept == [ln.split("#", 1)[1] for ln in cfg.read_text().splitlines() if "#" in ln]
    assert (tmp_path / "fig" / "tune_vehicle2.png").stat().st_size > 10_000
    assert main(["check-config", str(cfg)]) == 0


def test_a_config_that_fails_its_check_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller: {}\n")
    assert main(["tune", str(bad)]) == 2
    assert "Traceback" not in capsys.readouterr().err
