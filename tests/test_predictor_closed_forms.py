"""Closed forms of e^{Gamma t} and of int_0^Ts e^{-Gamma theta}, against expm and quadrature.

Where the paper's printed form disagrees with the numerics, the numerics win; the tests at the
bottom pin down exactly which entries of the printed forms are wrong.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad_vec
from scipy.linalg import expm

from cacc.predictor import (
    expm_gamma,
    expm_gamma_printed,
    gamma,
    int_expm_neg_gamma,
    int_expm_neg_gamma_printed,
)

RTOL = 1e-10
# (tau_i, tau_{i-1}, t): Table 2's pairs with D_i, D_i - D_{i-1} (negative for vehicle 3), Ts
CASES = [
    (0.067, 0.067, 0.3), (0.067, 0.067, 0.15), (0.1, 0.067, 0.6), (0.1, 0.067, 0.3),
    (0.2, 0.1, 0.4), (0.2, 0.1, -0.2), (0.15, 0.2, 0.3), (0.15, 0.2, -0.1),
    (0.067, 0.067, 0.01), (0.5, 0.05, 2.0),
]


def close(a, b, rtol=RTOL):
    # relative per entry, against the matrix scale for entries that are zero or tiny
    scale = np.maximum(np.abs(b), 1e-3 * np.max(np.abs(b)))
    return np.max(np.abs(a - b) / scale) <= rtol


@pytest.mark.parametrize("tau,tau_prev,t", CASES)
def test_expm_gamma_matches_scipy(tau, tau_prev, t):
    assert close(expm_gamma(tau, tau_prev, t), expm(gamma(tau, tau_prev) * t))


def quadrature(tau, tau_prev, ts):
    g = gamma(tau, tau_prev)
    val, _err = quad_vec(lambda th: expm(-g * th), 0.0, ts, epsabs=0, epsrel=1e-13)
    return val


@pytest.mark.parametrize("tau,tau_prev,ts", [(0.067, 0.067, 0.01), (0.1, 0.067, 0.01),
                                             (0.2, 0.1, 0.01), (0.15, 0.2, 0.01),
                                             (0.067, 0.2, 0.05), (0.3, 0.1, 0.2)])
def test_integral_matches_quadrature(tau, tau_prev, ts):
    assert close(int_expm_neg_gamma(tau, tau_prev, ts), quadrature(tau, tau_prev, ts))


# where e^{-t/tau_{i-1}} is not negligible, so the printed sign error shows
VISIBLE = [c for c in CASES if abs(c[2]) / c[1] < 10]


@pytest.mark.parametrize("tau,tau_prev,t", VISIBLE)
def test_printed_expm_is_wrong_only_in_entry_1_5(tau, tau_prev, t):
    """The paper prints -tau_{i-1}^2 e^{-t/tau_{i-1}} in row 1, column 5; it is +."""
    printed, exact = expm_gamma_printed(tau, tau_prev, t), expm(gamma(tau, tau_prev) * t)
    wrong = ~np.isclose(printed, exact, rtol=1e-9, atol=1e-12)
    assert wrong[0, 4] and wrong.sum() == 1
    assert printed[0, 4] - exact[0, 4] == pytest.approx(
        -2 * tau_prev**2 * np.exp(-t / tau_prev), rel=1e-9)


@pytest.mark.parametrize("tau,tau_prev,ts", [(0.067, 0.067, 0.01), (0.2, 0.1, 0.01)])
def test_printed_integral_has_the_wrong_sign_in_entry_1_5(tau, tau_prev, ts):
    printed, exact = int_expm_neg_gamma_printed(tau, tau_prev, ts), quadrature(tau, tau_prev, ts)
    wrong = ~np.isclose(printed, exact, rtol=1e-9, atol=1e-15)
    assert wrong[0, 4] and wrong.sum() == 1
    assert printed[0, 4] == pytest.approx(-exact[0, 4], rel=1e-9)
