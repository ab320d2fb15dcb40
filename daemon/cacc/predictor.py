"""The predictor-based CACC law implemented with zero-order hold: eqs. (CLD), (8), (9).

Pure numpy, no I/O. ``predictor_gains`` folds eq. (8) into one gain row so that a tick is

    u_k = K . xbar_k + g . [u_{i,k-1} .. u_{i,k-l_i}] + h . [u_{i-1,m,k-1} .. u_{i-1,m,k-l_{i-1}}]

with K = k^T e^{Gamma D_i}, g_j = k^T Q_j B_i, h_j = k^T e^{Gamma (D_i - D_{i-1})} Q_j B_1i.

The paper prints closed forms for e^{Gamma t} and for the integral of e^{-Gamma theta}; two of
their entries carry a sign error (column 5 of row 1 in both, the preceding vehicle's effect on
spacing). The forms here are derived anew and checked against ``scipy.linalg.expm`` and
quadrature in the tests, which also show the printed forms failing that check.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

@dataclass(frozen=True)
class LawParams:
    """What one vehicle's law needs: its model, its predecessor's, the gains and the timing."""

    tau: float  # s, tau_i
    tau_prev: float  # s, tau_{i-1}
    ts: float  # s
    delay_ticks: int  # l_i, D_i = l_i Ts
    prev_delay_ticks: int  # l_{i-1}
    alpha: float
    b: float
    c: float
    headway: float  # s, h_i
    use_predecessor: bool = True  # False: ACC fallback, no u_{i-1} terms

    @property
    def delay(self) -> float:
        return self.delay_ticks * self.ts

    @property
    def prev_delay(self) -> float:
        return self.prev_delay_ticks * self.ts


@dataclass(frozen=True)
class PredictorGains:
    k: Vector  # gain vector of (CLD) acting on q
    K: Vector  # k^T e^{Gamma D_i}, acting on xbar_k
    g: Vector  # on the ego's own past commands, newest first
    h: Vector  # on the predecessor's past commands, newest first

    @property
    def ego_len(self) -> int:
        return int(self.g.size)

    @property
    def pred_len(self) -> int:
        return int(self.h.size)


def gamma(tau: float, tau_prev: float) -> Matrix:
    """Gamma_i of (C3)."""
    g = np.zeros((5, 5))
    g[0, 1], g[0, 2], g[1, 3], g[2, 4] = -1.0, 1.0, 1.0, 1.0
    g[3, 3], g[4, 4] = -1.0 / tau, -1.0 / tau_prev
    return g


def b_ego(tau: float) -> Vector:
    """B_i of (C2)."""
    return np.array([0.0, 0.0, 0.0, 1.0 / tau, 0.0])


def b_prev(tau_prev: float) -> Vector:
    """B_1i of (C2)."""
    return np.array([0.0, 0.0, 0.0, 0.0, 1.0 / tau_prev])


def _lag_terms(tau: float, t: float) -> tuple[float, float, float]:
    """e^{-t/tau}, tau (1 - e^{-t/tau}) and tau^2 (1 - e^{-t/tau}) - t tau, accurately."""
    em1 = np.expm1(-t / tau)  # e^{-t/tau} - 1
    return 1.0 + em1, -tau * em1, -tau * tau * em1 - t * tau


def expm_gamma(tau: float, tau_prev: float, t: float) -> Matrix:
    """e^{Gamma_i t} in closed form, for any real t (t = D_i - D_{i-1} may be negative)."""
    e, v, s = _lag_terms(tau, t)
    ep, vp, sp = _lag_terms(tau_prev, t)
    m = np.eye(5)
    m[0, 1], m[0, 2] = -t, t
    m[0, 3], m[1, 3], m[3, 3] = s, v, e
    m[0, 4], m[2, 4], m[4, 4] = -sp, vp, ep
    return m


def int_expm_neg_gamma(tau: float, tau_prev: float, ts: float) -> Matrix:
    """The integral of e^{-Gamma_i theta} over theta in [0, Ts], in closed form (Co_3)."""

    def lag(tau_: float) -> tuple[float, float, float]:
        em1 = np.expm1(ts / tau_)  # e^{Ts/tau} - 1
        a = tau_ * em1
        v = tau_ * ts - tau_ * tau_ * em1
        s = tau_ * tau_ * ts + tau_ * ts * ts / 2.0 - tau_**3 * em1
        return a, v, s

    a, v, s = lag(tau)
    ap, vp, sp = lag(tau_prev)
    m = np.eye(5) * ts
    m[0, 1], m[0, 2] = ts * ts / 2.0, -ts * ts / 2.0
    m[0, 3], m[1, 3], m[3, 3] = s, v, a
    m[0, 4], m[2, 4], m[4, 4] = -sp, vp, ap
    return m


def gain_vector(tau: float, alpha: float, b: float, c: float, headway: float) -> Vector:
    """k of (CLD) and (CLN): u = k . q, with q ordered as xbar."""
    return np.array([tau * alpha / headway, -tau * (alpha + b), tau * b, -tau * c, tau * c])


def q_matrices(p: LawParams, count: int) -> Matrix:
    """Q_j = e^{Gamma j Ts} int_0^Ts e^{-Gamma theta} d theta, j = 1..count: (count, 5, 5)."""
    integral = int_expm_neg_gamma(p.tau, p.tau_prev, p.ts)
    out = np.empty((count, 5, 5))
    for j in range(1, count + 1):
        out[j - 1] = expm_gamma(p.tau, p.tau_prev, j * p.ts) @ integral
    return out


def predictor_gains(p: LawParams) -> PredictorGains:
    """Fold eq. (8) into the gain row used every tick."""
    k = gain_vector(p.tau, p.alpha, p.b, p.c, p.headway)
    big_k = k @ expm_gamma(p.tau, p.tau_prev, p.delay)
    qi = q_matrices(p, p.delay_ticks)
    g = np.einsum("i,jik,k->j", k, qi, b_ego(p.tau)) if p.delay_ticks else np.zeros(0)
    if p.use_predecessor and p.prev_delay_ticks:
        shift = expm_gamma(p.tau, p.tau_prev, p.delay - p.prev_delay)
        qp = q_matrices(p, p.prev_delay_ticks)
        h = np.einsum("i,il,jlk,k->j", k, shift, qp, b_prev(p.tau_prev))
    else:
        h = np.zeros(0)
    return PredictorGains(k=k, K=big_k, g=np.ascontiguousarray(g), h=np.ascontiguousarray(h))


def predictor_state(p: LawParams, xbar: Vector, ego_past: Vector, pred_past: Vector) -> Vector:
    """q_k of eq. (8) in matrix form, newest-first histories; the reference for the gains."""
    from scipy.linalg import expm  # reference path only: the tick never calls it

    gam = gamma(p.tau, p.tau_prev)
    integral = _quad_integral(gam, p.ts)
    q = expm(gam * p.delay) @ xbar
    for j in range(1, p.delay_ticks + 1):
        q = q + expm(gam * j * p.ts) @ integral @ b_ego(p.tau) * ego_past[j - 1]
    if p.use_predecessor and p.prev_delay_ticks:
        acc = np.zeros(5)
        for j in range(1, p.prev_delay_ticks + 1):
            acc = acc + expm(gam * j * p.ts) @ integral @ b_prev(p.tau_prev) * pred_past[j - 1]
        q = q + expm(gam * (p.delay - p.prev_delay)) @ acc
    return q


def _quad_integral(gam: Matrix, ts: float) -> Matrix:
    """int_0^Ts e^{-Gamma theta} d theta via the Van Loan block exponential."""
    from scipy.linalg import expm

    n = gam.shape[0]
    block = np.zeros((2 * n, 2 * n))
    block[:n, :n] = -gam
    block[:n, n:] = np.eye(n)
    return expm(block * ts)[:n, n:]


def naive_command(p: LawParams, xbar: Vector, ego_past: Vector, pred_past: Vector) -> float:
    """u_k = k . q_k with q_k from the matrix form, recomputing everything: the slow baseline."""
    k = gain_vector(p.tau, p.alpha, p.b, p.c, p.headway)
    return float(k @ predictor_state(p, xbar, ego_past, pred_past))


def nominal_command(p: LawParams, xbar: Vector) -> float:
    """The delay-free law (CLN)."""
    return float(gain_vector(p.tau, p.alpha, p.b, p.c, p.headway) @ xbar)


# The closed forms as printed in the paper, kept only so the tests can show where they differ.

def expm_gamma_printed(tau: float, tau_prev: float, t: float) -> Matrix:
    m = expm_gamma(tau, tau_prev, t)
    m[0, 4] = -tau_prev**2 + t * tau_prev - tau_prev**2 * np.exp(-t / tau_prev)
    return m


def int_expm_neg_gamma_printed(tau: float, tau_prev: float, ts: float) -> Matrix:
    m = int_expm_neg_gamma(tau, tau_prev, ts)
    tp = tau_prev
    m[0, 4] = tp / 2.0 * (ts**2 + 2 * ts * tp - 2 * (-1 + np.exp(ts / tp)) * tp**2)
    return m
