"""The closed-form zero-order-hold discretisations equal Van Loan's matrix exponential.

``cacc.plant.discretise`` (the simulator's, the HIL's and the exact analysis' plant) and
``cacc.stability.magnitude_matrix`` (the daemon's start-up gate) use closed forms so that
neither needs scipy at run time; here they are held to ``scipy.linalg.expm`` of the block
matrices they replace.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from cacc.plant import discretise, lag_matrices
from cacc.stability import magnitude_matrix

# (tau, dt): plant steps of 1 ms and ticks of 10 ms for Table 2's lags and a slow actuator,
# up to steps far longer than the lag
CASES = [(0.067, 0.001), (0.1, 0.001), (0.2, 0.01), (0.5, 0.01), (0.067, 0.3), (0.05, 2.0),
         (0.5, 0.25), (0.5, 0.2501)]  # either side of the switch to the series


def van_loan(tau: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    a, b = lag_matrices(tau)
    block = np.zeros((4, 4))
    block[:3, :3], block[:3, 3] = a, b
    e = expm(block * dt)
    return e[:3, :3], e[:3, 3]


def magnitude_by_expm(tau, alpha, b, c, headway, ts):
    a_bar = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0 / tau]])
    b_bar = np.array([[0.0], [0.0], [1.0 / tau]])
    k_bar = np.array([[tau * alpha / headway, -tau * (alpha + b), -tau * c]])
    block = np.zeros((6, 6))
    block[:3, :3], block[:3, 3:] = -a_bar, np.eye(3)
    integ = expm(block * ts)[:3, 3:]
    return expm(a_bar * ts) @ (np.eye(3) + integ @ (b_bar @ k_bar))


@pytest.mark.parametrize("tau,dt", CASES)
def test_plant_discretisation_is_van_loans(tau, dt):
    phi, gam = discretise(tau, dt)
    phi_ref, gam_ref = van_loan(tau, dt)
    np.testing.assert_allclose(phi, phi_ref, rtol=1e-12, atol=1e-15)
    # Gamma's position entry is ~dt^3 / (6 tau): relative, not absolute, is what matters
    np.testing.assert_allclose(gam, gam_ref, rtol=1e-7, atol=0)


@settings(max_examples=200, deadline=None)
@given(tau=st.floats(0.02, 2.0), dt=st.floats(1e-4, 3.0))
def test_plant_discretisation_property(tau, dt):
    phi, gam = discretise(tau, dt)
    phi_ref, gam_ref = van_loan(tau, dt)
    np.testing.assert_allclose(phi, phi_ref, rtol=1e-9, atol=1e-13)
    np.testing.assert_allclose(gam, gam_ref, rtol=1e-6, atol=1e-13)


@pytest.mark.parametrize("tau,dt", [(1.0, 1e-5), (0.5, 1e-4), (0.067, 1e-6)])
def test_a_step_far_shorter_than_the_lag_keeps_its_digits(tau, dt):
    """Where Gamma's position entry (~dt^3 / (6 tau)) is the difference of terms ~tau dt,
    expm and the plain closed form lose digits; the series keeps them."""
    _, gam = discretise(tau, dt)
    x = dt / tau
    series = tau * tau * (x**3 / 6 - x**4 / 24 + x**5 / 120)
    assert gam[0] == pytest.approx(series, rel=1e-12)
    assert gam[1] == pytest.approx(tau * (x**2 / 2 - x**3 / 6 + x**4 / 24), rel=1e-12)


@settings(max_examples=200, deadline=None)
@given(tau=st.floats(0.02, 2.0), alpha=st.floats(0.1, 20.0), b=st.floats(0.1, 30.0),
       c=st.floats(0.0, 1.0), headway=st.floats(0.2, 2.0), ratio=st.floats(0.01, 4.0))
def test_magnitude_matrix_is_the_expm_form(tau, alpha, b, c, headway, ratio):
    # Ts up to 4 tau: beyond, e^{Ts/tau} in the integral against e^{-Ts/tau} in e^{A Ts}
    # leaves either evaluation only as many digits as e^{Ts/tau} leaves of sixteen
    ts = ratio * tau
    ref = magnitude_by_expm(tau, alpha, b, c, headway, ts)
    got = magnitude_matrix(tau, alpha, b, c, headway, ts)
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())


def test_magnitude_matrix_takes_an_array_of_sampling_times():
    ts = np.array([0.01, 0.1, 1.0])
    batch = magnitude_matrix(0.1, 1.2, 3.1, 0.3, 0.7, ts)
    assert batch.shape == (3, 3, 3)
    for m, t in zip(batch, ts, strict=True):
        np.testing.assert_allclose(m, magnitude_by_expm(0.1, 1.2, 3.1, 0.3, 0.7, t),
                                   rtol=1e-10, atol=1e-12)
