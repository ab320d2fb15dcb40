"""Vehicle stability (matrix "Magnitude") and string stability (Appendix A's G_i(z)).

Vehicle stability, Corollary 3.4 of the reference: the eigenvalues of
    e^{A Ts} (I + int_0^Ts e^{-A w} dw B K)
lie inside the unit circle. String stability: sup_w |G_i(e^{j w Ts})| <= 1 where G_i is the
Tustin image of the continuous G^_i(s) (A.24). Every function here takes arrays where a sweep
needs them, so grid sweeps are vectorised.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .config import VehicleConfig
from .predictor import expm_gamma, int_expm_neg_gamma

STRING_TOLERANCE = 1e-9  # sup|G| = 1 exactly at w = 0 (G(1) = 1); allow rounding above it
OMEGA_POINTS = 2000
REFINE_ROUNDS, REFINE_POINTS = 3, 201  # closing in on a grid peak (refine_peak)
# Gamma_i's state is [s, v, v_{i-1}, a, a_{i-1}] (predictor.gamma): the ego's s, v, a
EGO = [0, 1, 3]
TS_SCAN_MAX = 10.0  # s, upper end of the Ts-limit scan
TS_LIMIT_XTOL = 1e-10  # s, how closely the Ts limit is bracketed


# --- vehicle stability --------------------------------------------------------------------------

def magnitude_matrix(tau: float, alpha: float, b: float, c: float, headway: float,
                     ts: NDArray[np.float64] | float) -> NDArray[np.float64]:
    """The matrix (Magnitude) for one Ts or an array of them, shape (..., 3, 3)."""
    b_bar = np.array([[0.0], [0.0], [1.0 / tau]])
    k_bar = np.array([[tau * alpha / headway, -tau * (alpha + b), -tau * c]])
    ts_arr = np.atleast_1d(np.asarray(ts, dtype=float))
    # A = [[0, -1, 0], [0, 0, 1], [0, 0, -1/tau]] on [s, v, a] is Gamma_i restricted to the
    # ego's states, which Gamma_i maps into themselves: e^{A t} and int_0^t e^{-A w} dw are
    # those blocks of the predictor's closed forms (the tests hold them to expm)
    ego = np.ix_(EGO, EGO)
    e_at = np.stack([expm_gamma(tau, tau, t)[ego] for t in ts_arr])
    integ = np.stack([int_expm_neg_gamma(tau, tau, t)[ego] for t in ts_arr])
    m = e_at @ (np.eye(3) + integ @ (b_bar @ k_bar))
    return m if np.ndim(ts) else m[0]


def spectral_radius(tau: float, alpha: float, b: float, c: float, headway: float,
                    ts: NDArray[np.float64] | float) -> NDArray[np.float64] | float:
    m = magnitude_matrix(tau, alpha, b, c, headway, ts)
    rho = np.max(np.abs(np.linalg.eigvals(m)), axis=-1)
    return rho if np.ndim(ts) else float(rho)


def ts_limit(tau: float, alpha: float, b: float, c: float, headway: float,
             scan_max: float = TS_SCAN_MAX) -> float:
    """Largest Ts below which the spectral radius stays under 1 (the first crossing)."""
    grid = np.linspace(1e-3, scan_max, 1000)
    rho = spectral_radius(tau, alpha, b, c, headway, grid)
    above = np.nonzero(np.asarray(rho) >= 1.0)[0]
    if above.size == 0:
        return float("inf")
    n = int(above[0])
    if n == 0:
        return 0.0

    # bisection on the scan's bracket: the crossing to TS_LIMIT_XTOL in ~24 steps, numpy only
    # (the wheel's install runs `cacc analyze` without the analysis extra)
    lo, hi = float(grid[n - 1]), float(grid[n])
    while hi - lo > TS_LIMIT_XTOL:
        mid = 0.5 * (lo + hi)
        if float(spectral_radius(tau, alpha, b, c, headway, mid)) >= 1.0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


# --- string stability ---------------------------------------------------------------------------

@dataclass(frozen=True)
class PairParams:
    """Vehicle i and its predecessor, as G_i needs them."""

    tau: float
    tau_prev: float
    delay: float  # D_i, s
    prev_delay: float  # D_{i-1}, s
    alpha: float
    b: float
    c: float
    headway: float
    ts: float

    @classmethod
    def of(cls, cfg: VehicleConfig) -> PairParams:
        g = cfg.gains
        return cls(cfg.ego.tau, cfg.preceding.tau, cfg.ego.delay_ticks * cfg.ts,
                   cfg.preceding.delay_ticks * cfg.ts, g.alpha, g.b, g.c, g.headway, cfg.ts)


def _numerator_terms(p: PairParams, alpha: Any, b: Any, delta: Any) -> tuple[Any, Any, Any]:
    """delta_i(s) = e^{-(D_i - D_{i-1}) s} (A s^2 + B s + C), coefficients A, B, C."""
    ah = alpha / p.headway
    tp = p.tau_prev
    a2 = (ah * tp * delta + b * tp - ah * tp**2
          + np.exp(-delta / tp) * (ah * tp**2 - b * tp + p.c))
    return a2, delta * ah + b, ah


def g_continuous(p: PairParams, w: NDArray[np.float64]) -> NDArray[np.complex128]:
    """G^_i(j w) of (A.24)."""
    return g_hat(p, 1j * np.asarray(w, dtype=float))


def g_hat(p: PairParams, s: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """G^_i(s) of (A.24) at complex s."""
    delta = p.delay - p.prev_delay
    a2, b1, c0 = _numerator_terms(p, p.alpha, p.b, delta)
    num = np.exp(-delta * s) * (a2 * s**2 + b1 * s + c0)
    den = s**3 + (1.0 / p.tau + p.c) * s**2 + (p.alpha + p.b) * s + p.alpha / p.headway
    return num / den


def tustin_coefficients(p: PairParams, alpha: Any = None, b: Any = None,
                        delta: Any = None) -> tuple[list[Any], list[Any]]:
    """f_{1..4,i} and g_{1..4,i} of (Gz), as printed in Appendix A (arrays broadcast)."""
    alpha = p.alpha if alpha is None else alpha
    b = p.b if b is None else b
    delta = p.delay - p.prev_delay if delta is None else delta
    h, tau, c, ts = p.headway, p.tau, p.c, p.ts
    a2, b1, _ = _numerator_terms(p, alpha, b, delta)
    x = 4 * a2 * h * tau * ts
    y = 2 * b1 * h * tau * ts**2
    z = alpha * tau * ts**3
    f = [x + y + z, -x + y + 3 * z, -x - y + 3 * z, x - y + z]
    q = 4 * h * ts + 4 * c * h * tau * ts
    r = 2 * alpha * h * tau * ts**2 + 2 * b * h * tau * ts**2
    g = [8 * h * tau + q + r + z, -24 * h * tau - q + r + 3 * z,
         24 * h * tau - q - r + 3 * z, -8 * h * tau + q - r + z]
    return f, g


def _gain_squared_coefficients(p: PairParams, alpha: Any, b: Any,
                               delta: Any) -> tuple[list[Any], list[Any]]:
    """|G_i(e^{jwTs})|^2 = P(x) / Q(x) with x = nu^2, nu = (2/Ts) tan(w Ts / 2).

    Tustin maps the unit circle onto the imaginary axis, s = j nu, so the magnitude is that of
    G^_i's rational part (A s^2 + B s + C) / (s^3 + d2 s^2 + d1 s + d0) at j nu (the delay
    has unit modulus): real polynomials in x, exact at DC (P(0) / Q(0) = C^2 / d0^2 = 1).
    """
    a2, b1, c0 = _numerator_terms(p, alpha, b, delta)
    d0, d1, d2 = alpha / p.headway, alpha + b, 1.0 / p.tau + p.c
    pc = [c0 * c0, b1 * b1 - 2.0 * a2 * c0, a2 * a2]
    qc = [d0 * d0, d1 * d1 - 2.0 * d0 * d2, d2 * d2 - 2.0 * d1 + 0.0 * d0, 1.0 + 0.0 * d0]
    return pc, qc


def _x_of(p: PairParams, w: Any) -> Any:
    nu = 2.0 / p.ts * np.tan(np.asarray(w, dtype=float) * p.ts / 2.0)
    return nu * nu


def g_discrete_magnitude(p: PairParams, w: NDArray[np.float64], alpha: Any = None,
                         b: Any = None, delta: Any = None) -> NDArray[np.float64]:
    """|G_i(e^{j w Ts})|; the pure delay z^{-(l_i - l_{i-1})} has unit modulus.

    ``alpha``, ``b``, ``delta`` may be arrays; they broadcast against a trailing ``w`` axis.
    """
    alpha = p.alpha if alpha is None else np.asarray(alpha)[..., None]
    b = p.b if b is None else np.asarray(b)[..., None]
    delta = p.delay - p.prev_delay if delta is None else np.asarray(delta)[..., None]
    pc, qc = _gain_squared_coefficients(p, alpha, b, delta)
    x = _x_of(p, w)
    num = (pc[2] * x + pc[1]) * x + pc[0]
    den = ((qc[3] * x + qc[2]) * x + qc[1]) * x + qc[0]
    return np.sqrt(num / den)


def omega_grid(ts: float, points: int = OMEGA_POINTS) -> NDArray[np.float64]:
    """0, then log-spaced up to the Nyquist frequency pi/Ts."""
    return np.concatenate([[0.0], np.logspace(-3, np.log10(np.pi / ts), points - 1)])


def sup_gain(p: PairParams) -> tuple[float, float]:
    """sup_w |G_i(e^{j w Ts})| and the w where it is reached, refined around the grid peak."""
    w = omega_grid(p.ts)
    mag = g_discrete_magnitude(p, w)
    n = int(np.argmax(mag))
    best, w_best = float(mag[n]), float(w[n])
    if n == 0:
        return best, 0.0  # the supremum is G(1) = 1 at w = 0
    lo, hi = w[n - 1], w[min(n + 1, w.size - 1)]
    if hi > lo:
        w_fine, fine = refine_peak(lambda x: g_discrete_magnitude(p, x), lo, hi)
        if fine > best:
            best, w_best = fine, w_fine
    return best, w_best


def refine_peak(f: Any, lo: float, hi: float, rounds: int = REFINE_ROUNDS,
                points: int = REFINE_POINTS) -> tuple[float, float]:
    """(x, f(x)) at the largest value of a smooth ``f`` on [lo, hi], from grids that close in
    on the best point, each ``points - 1`` times finer than the last: after three rounds of
    201 points the argument is within 1e-6 of the bracket and the value within ~1e-12."""
    best_x, best = lo, -np.inf
    for _ in range(rounds):
        x = np.linspace(lo, hi, points)
        y = f(x)
        j = int(np.argmax(y))
        if y[j] > best:
            best_x, best = float(x[j]), float(y[j])
        step = x[1] - x[0]
        lo, hi = max(lo, best_x - step), min(hi, best_x + step)
    return best_x, best


def sup_gain_grid(p: PairParams, alpha: NDArray[np.float64], b: NDArray[np.float64],
                  points: int = OMEGA_POINTS, chunk: int = 512) -> NDArray[np.float64]:
    """sup_w |G| over a grid of (alpha, b), shape (len(alpha), len(b)).

    P and Q over all frequencies are two small real matrix products per chunk of gain pairs
    (coefficients times powers of x), so the sweep runs at BLAS speed; chunks of 512 pairs
    keep the (512, W) blocks in cache.
    """
    x = _x_of(p, omega_grid(p.ts, points))
    xp = np.vstack([np.ones_like(x), x, x * x, x * x * x])  # (4, W)
    aa, bb = np.meshgrid(np.asarray(alpha, float), np.asarray(b, float), indexing="ij")
    aa, bb = aa.ravel(), bb.ravel()
    pc, qc = _gain_squared_coefficients(p, aa, bb, p.delay - p.prev_delay)
    pcm = np.ascontiguousarray(np.column_stack([np.broadcast_to(c, aa.size) for c in pc]))
    qcm = np.ascontiguousarray(np.column_stack([np.broadcast_to(c, aa.size) for c in qc]))
    xp3 = np.ascontiguousarray(xp[:3])
    out = np.empty(aa.size)
    for lo in range(0, aa.size, chunk):
        pm = pcm[lo:lo + chunk] @ xp3
        np.divide(pm, qcm[lo:lo + chunk] @ xp, out=pm)
        out[lo:lo + chunk] = pm.max(axis=1)
    np.sqrt(out, out=out)
    return out.reshape(len(alpha), len(b))
