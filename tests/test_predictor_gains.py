"""The precomputed gains equal the matrix form of eq. (8), and the special cases hold."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cacc.config import load_config
from cacc.control import law_params
from cacc.predictor import LawParams, nominal_command, predictor_gains, predictor_state

from .conftest import CONFIG


def command(g, xbar, ego, pred):
    return float(g.K @ xbar + g.g @ ego + g.h @ pred)


def params(i: int) -> LawParams:
    return law_params(load_config(CONFIG / f"vehicle{i}.yaml"))


@pytest.mark.parametrize("vehicle", [1, 2, 3, 4])
def test_gains_equal_matrix_form_on_random_inputs(vehicle):
    p = params(vehicle)
    g = predictor_gains(p)
    rng = np.random.default_rng(vehicle)
    k = g.k
    for _ in range(5):
        xbar = rng.normal(size=5) * [5, 10, 10, 1, 1]
        ego = rng.normal(size=p.delay_ticks)
        pred = rng.normal(size=p.prev_delay_ticks)
        q = predictor_state(p, xbar, ego, pred)
        assert command(g, xbar, ego, pred) == pytest.approx(float(k @ q), rel=1e-10, abs=1e-12)


def test_vehicle_3_has_d_i_below_d_prev_and_works():
    p = params(3)
    assert p.delay < p.prev_delay
    g = predictor_gains(p)
    assert g.ego_len == 40 and g.pred_len == 60
    assert np.all(np.isfinite(g.h))


@settings(max_examples=40, deadline=None)
@given(tau=st.floats(0.03, 0.5), tau_prev=st.floats(0.03, 0.5), l_i=st.integers(0, 40),
       l_p=st.integers(0, 40), c=st.floats(0, 2), seed=st.integers(0, 1000))
def test_gains_equal_matrix_form_property(tau, tau_prev, l_i, l_p, c, seed):
    p = LawParams(tau, tau_prev, 0.01, l_i, l_p, 5.0, 10.0, c, 1.0)
    rng = np.random.default_rng(seed)
    xbar, ego, pred = rng.normal(size=5), rng.normal(size=l_i), rng.normal(size=l_p)
    want = float(predictor_gains(p).k @ predictor_state(p, xbar, ego, pred))
    assert command(predictor_gains(p), xbar, ego, pred) == pytest.approx(want, rel=1e-9,
                                                                          abs=1e-11)


def test_no_delays_reduce_exactly_to_the_nominal_law():
    p = dataclasses.replace(params(1), delay_ticks=0, prev_delay_ticks=0)
    g = predictor_gains(p)
    assert g.ego_len == 0 and g.pred_len == 0
    np.testing.assert_array_equal(g.K, g.k)
    xbar = np.array([1.5, 10.0, 9.0, 0.2, -0.3])
    assert command(g, xbar, g.g, g.h) == nominal_command(p, xbar)


def test_d_i_zero_removes_every_ego_delay_term():
    """With D_i = 0, K = k and no ego history; the predecessor's terms remain (D_{i-1} > 0)."""
    g = predictor_gains(dataclasses.replace(params(1), delay_ticks=0))
    np.testing.assert_array_equal(g.K, g.k)
    assert g.ego_len == 0 and g.pred_len == 15


def test_l_prev_zero_works():
    p = dataclasses.replace(params(2), prev_delay_ticks=0)
    g = predictor_gains(p)
    assert g.pred_len == 0
    xbar = np.ones(5)
    ego = np.linspace(-1, 1, p.delay_ticks)
    assert command(g, xbar, ego, g.h) == pytest.approx(
        float(g.k @ predictor_state(p, xbar, ego, np.zeros(0))), rel=1e-12)


def test_acc_fallback_has_no_predecessor_terms():
    p = dataclasses.replace(params(1), use_predecessor=False)
    g = predictor_gains(p)
    assert g.pred_len == 0 and g.ego_len == 30
