"""Gains with the largest robustness margin: (alpha, b, c) searched on the exact test.

For one vehicle's config (its tau_i and D_i, its predecessor's, D_c and h_i), every
candidate on a grid gets

* vehicle stability: the Magnitude matrix's spectral radius below 1 (the exact loop's,
  with the model right; ``cacc.exact``);
* a robustness margin: the largest eps (whole ticks, up to EPS_MAX) such that the exact
  sup |G_i| stays within the gate's tolerance for every actuator delay in [D_i - eps,
  D_i + eps] and every lag in tau_i (1 +/- TAU_SPREAD), while the law keeps assuming D_i
  and tau_i: how wrong the identification may be before the platoon amplifies.

Everything the law does is linear in the gain vector k = [tau a / h, -tau (a + b), tau b,
-tau c, tau c] (eq. (CLD)): K, g and h of eq. (8) are k times fixed matrices, so the whole
grid's frequency responses are a few matrix products per perturbed plant.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .config import VehicleConfig
from .control import law_params
from .exact import (
    Loop,
    closed_loop_matrix,
    denominator,
    history,
    numerator,
    plant_response,
    speed_ratio,
    sup_exact,
)
from .gate import EXACT_STRING_TOLERANCE
from .predictor import LawParams, b_ego, b_prev, expm_gamma, q_matrices
from .stability import magnitude_matrix

ALPHA = np.arange(0.5, 20.01, 0.5)  # the Fig. 2 ranges
B = np.arange(1.0, 30.01, 1.0)
C = np.array([0.0, 0.3, 1.0])
EPS_MAX = 20  # ticks: up to 0.2 s at Ts = 0.01 s either side of D_i
TAU_SPREAD = 0.2  # the lag may be 20 % off either way
TAU_FACTORS = np.linspace(1.0 - TAU_SPREAD, 1.0 + TAU_SPREAD, 5)
W_POINTS = 200
# A candidate must settle at least as the paper's tunings do: the spectral radius rho of its
# loop shrinks an error to 1 % within SETTLE (rho^(SETTLE / Ts) <= 0.01). Without it the
# largest delay margin goes to the most sluggish gains (alpha -> 0: no spacing feedback).
SETTLE = 10.0  # s; Table 2's vehicles: 6.3-9.4 s


@dataclass(frozen=True)
class Candidate:
    alpha: float
    b: float
    c: float
    margin_ticks: int  # -1: not string stable even with the model right
    margin: float  # s
    spectral_radius: float
    sup_gain: float  # exact, nominal plant, with D_c


@dataclass(frozen=True)
class Tuning:
    best: Candidate
    given: Candidate
    grid_alpha: NDArray[np.float64]
    grid_b: NDArray[np.float64]
    grid_c: NDArray[np.float64]
    margins: NDArray[np.int64]  # (c, alpha, b) ticks; -2: settles slower than SETTLE
    candidates: int
    perturbations: int  # plants tried per candidate at the largest margin


def _law_matrices(p: LawParams) -> tuple[NDArray[np.float64], ...]:
    """K = k M_K, g = k M_g, h = k M_h: eq. (8)'s rows are linear in the gain vector k."""
    m_k = expm_gamma(p.tau, p.tau_prev, p.delay)
    qi = q_matrices(p, p.delay_ticks) if p.delay_ticks else np.zeros((0, 5, 5))
    m_g = np.einsum("jik,k->ij", qi, b_ego(p.tau)) if p.delay_ticks else np.zeros((5, 0))
    if p.prev_delay_ticks:
        shift = expm_gamma(p.tau, p.tau_prev, p.delay - p.prev_delay)
        qp = q_matrices(p, p.prev_delay_ticks)
        m_h = np.einsum("il,jlk,k->ij", shift, qp, b_prev(p.tau_prev))
    else:
        m_h = np.zeros((5, 0))
    return m_k, m_g, m_h


def _gain_vectors(tau: float, headway: float, a: NDArray[np.float64], b: NDArray[np.float64],
                  c: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.column_stack([tau * a / headway, -tau * (a + b), tau * b, -tau * c, tau * c])


class _Grid:
    """Every candidate's law, and its exact |G| against any plant, all at once."""

    def __init__(self, cfg: VehicleConfig, a: NDArray[np.float64], b: NDArray[np.float64],
                 c: NDArray[np.float64]) -> None:
        self.cfg, self.law = cfg, law_params(cfg)
        self.a, self.b, self.c = a, b, c
        k = _gain_vectors(cfg.ego.tau, cfg.gains.headway, a, b, c)  # (N, 5)
        m_k, m_g, m_h = _law_matrices(self.law)
        self.K, self.g, self.h = k @ m_k, k @ m_g, k @ m_h
        ts = cfg.ts
        self.w = np.geomspace(1e-3, np.pi / ts, W_POINTS)
        self.z = np.exp(1j * self.w * ts)
        cticks = cfg.comm_delay_ticks
        self.tp = plant_response(cfg.preceding.tau, ts, cfg.preceding.delay_ticks, self.z)
        # N(z) and the own-history sum do not depend on the follower's plant: once for all
        self.num = numerator(self.K, history(self.z, self.h, cticks), self.tp, cticks, self.z)
        self.g_sum = history(self.z, self.g)  # (W, N)

    def sup(self, tau: float, delay_ticks: int, idx: NDArray[np.int64]) -> NDArray[np.float64]:
        """sup_w |G| of candidates ``idx`` with the follower's actuator (tau, delay)."""
        tf = plant_response(tau, self.cfg.ts, delay_ticks, self.z)
        den = denominator(self.K[idx], self.g_sum[:, idx], tf)
        return np.abs(speed_ratio(self.num[:, idx], den, tf, self.tp)).max(axis=0)

    def spectral_radius(self) -> NDArray[np.float64]:
        """The Magnitude matrix's of every candidate: e^{A Ts} (I + int e^{-Aw} dw B k_bar)
        is e^{A Ts} plus a rank-one term in k_bar = [tau a / h, -tau (a + b), -tau c]."""
        cfg = self.cfg
        tau, h = cfg.ego.tau, cfg.gains.headway
        e_at = magnitude_matrix(tau, 0.0, 0.0, 0.0, h, cfg.ts)  # k_bar = 0
        # the rank-one term's column: from k_bar = [1, 0, 0] (a = h / tau, b = -a)
        col = (magnitude_matrix(tau, h / tau, -h / tau, 0.0, h, cfg.ts) - e_at)[:, 0]
        kbar = np.column_stack([tau * self.a / h, -tau * (self.a + self.b), -tau * self.c])
        m = e_at + col[None, :, None] * kbar[:, None, :]
        return np.max(np.abs(np.linalg.eigvals(m)), axis=-1)


def settling_radius(ts: float) -> float:
    return float(0.01 ** (ts / SETTLE))


def margins(grid: _Grid, among: NDArray[np.int64] | None = None,
            tol: float = EXACT_STRING_TOLERANCE, eps_max: int = EPS_MAX) -> NDArray[np.int64]:
    """Each candidate's margin in ticks: the largest eps at which every delay within eps of
    D_i, with every lag of the spread, keeps sup |G| <= 1 + tol (-1: not even eps = 0).
    Each eps adds only its two new delays, tried on the candidates still in; the search
    stops at ``eps_max``."""
    cfg = grid.cfg
    d0, tau0 = cfg.ego.delay_ticks, cfg.ego.tau
    alive = np.arange(grid.a.size) if among is None else among
    margin = np.full(grid.a.size, -1, dtype=np.int64)
    for eps in range(eps_max + 1):
        for d in sorted({max(0, d0 - eps), d0 + eps}):
            for f in TAU_FACTORS:
                if alive.size:
                    alive = alive[grid.sup(tau0 * float(f), d, alive) <= 1.0 + tol]
        if not alive.size:
            break
        margin[alive] = eps
    return margin if among is None else margin[among]


def tune(cfg: VehicleConfig, alpha: NDArray[np.float64] = ALPHA,
         b: NDArray[np.float64] = B, c: NDArray[np.float64] = C,
         eps_max: int = EPS_MAX) -> Tuning:
    cc, aa, bb = (x.ravel() for x in np.meshgrid(c, alpha, b, indexing="ij"))
    grid = _Grid(cfg, aa, bb, cc)
    rho = grid.spectral_radius()
    m = np.full(aa.size, -2, dtype=np.int64)  # -2: too slow or vehicle unstable
    fast = np.nonzero(rho <= settling_radius(cfg.ts))[0]
    m[fast] = margins(grid, fast, eps_max=eps_max)
    nominal = grid.sup(cfg.ego.tau, cfg.ego.delay_ticks, np.arange(aa.size))
    # the largest margin; among equals, the least amplification with the model right, then
    # the fastest settling (the smallest spectral radius): away from the region's edges
    order = np.lexsort((rho, np.round(nominal, 6), -m))
    n = int(order[0])
    best = _candidate(cfg, float(aa[n]), float(bb[n]), float(cc[n]), int(m[n]), float(rho[n]))
    g = cfg.gains
    given = _candidate_of(cfg, g.alpha, g.b, g.c, eps_max)
    if (given.margin_ticks, -given.sup_gain) >= (best.margin_ticks, -best.sup_gain) \
            and given.spectral_radius <= settling_radius(cfg.ts):
        best = given  # nothing on the grid beats the gains the config has
    return Tuning(best, given, alpha, b, c, m.reshape(c.size, alpha.size, b.size),
                  candidates=int(aa.size), perturbations=_plants(best.margin_ticks))


def _plants(eps: int) -> int:
    return TAU_FACTORS.size * (2 * max(eps, 0) + 1)


def _candidate(cfg: VehicleConfig, a: float, b: float, c: float, margin: int,
               rho: float) -> Candidate:
    loop = dataclasses.replace(Loop.of(cfg), law=dataclasses.replace(law_params(cfg), alpha=a,
                                                                     b=b, c=c))
    sup, _ = sup_exact(loop)
    margin = _vehicle_stable_within(loop, margin)
    return Candidate(a, b, c, margin, margin * cfg.ts if margin >= 0 else -1.0, rho, sup)


def _vehicle_stable_within(loop: Loop, margin: int) -> int:
    """The margin, cut back to where every perturbed plant's closed loop (the exact matrix,
    the wrong delay and lag included) keeps its spectral radius below 1."""
    for eps in range(max(margin, -1) + 1):
        for d in sorted({max(0, loop.delay_ticks - eps), loop.delay_ticks + eps}):
            for f in TAU_FACTORS:
                plant = dataclasses.replace(loop, tau=loop.tau * float(f), delay_ticks=d)
                if np.max(np.abs(np.linalg.eigvals(closed_loop_matrix(plant)))) >= 1.0:
                    return eps - 1
    return margin


def _candidate_of(cfg: VehicleConfig, a: float, b: float, c: float,
                  eps_max: int = EPS_MAX) -> Candidate:
    grid = _Grid(cfg, np.array([a]), np.array([b]), np.array([c]))
    rho = float(grid.spectral_radius()[0])
    # the given gains: judged, however slow
    m = int(margins(grid, eps_max=eps_max)[0]) if rho < 1.0 else -2
    return _candidate(cfg, a, b, c, m, rho)
