"""The sampled-data loop exactly, at the sampling instants: string and vehicle stability
without the paper's Tustin approximation, with the V2V delay D_c counted.

At the ticks, vehicle i-1 and vehicle i are finite-dimensional discrete-time LTI systems:
each plant (position, speed, acceleration, a' = (u - a) / tau) under a zero-order hold is
x[k+1] = Phi x[k] + Gamma u[k - l] exactly, and the controller is the tick the daemon runs,

    u_i[k] = K . [p_{i-1}[k] - p_i[k], v_i[k], v_{i-1}[k - c], a_i[k], a_{i-1}[k - c]]
             + sum_j g_j u_i[k - j] + sum_j h_j u_{i-1}[k - c - j]

with c = D_c / Ts (the V2V frame carries the sender's tick k - c). In z, with T(z) =
(zI - Phi)^-1 Gamma z^-l each plant's response to its command, that is one scalar equation
for U_i in terms of U_{i-1}, and

    G_i(z) = V_i(z) / V_{i-1}(z) = T_i,v(z) N(z) / (D(z) T_{i-1},v(z))

    N(z) = K0 T_{i-1},p + z^-c (K2 T_{i-1},v + K4 T_{i-1},a) + z^-c sum_j h_j z^-j
    D(z) = 1 - sum_j g_j z^-j + K0 T_i,p - K1 T_i,v - K3 T_i,a

exact on the unit circle (no Tustin, the true hold, D_c included). Vehicle stability is
the follower's own closed loop (its plant, its command history) with the predecessor
still: the spectral radius of that matrix, exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .config import VehicleConfig
from .control import law_params
from .plant import discretise
from .predictor import LawParams, predictor_gains
from .stability import omega_grid, refine_peak

Complex = NDArray[np.complex128]


def plant_response(tau: float, ts: float, delay_ticks: int, z: Complex) -> Complex:
    """T(z) = (zI - Phi)^-1 Gamma z^-l at each z: (len(z), 3) for p, v, a."""
    phi, gam = discretise(tau, ts)
    m = z[:, None, None] * np.eye(3) - phi
    t = np.linalg.solve(m, np.broadcast_to(gam, (z.size, 3))[..., None])[..., 0]
    return t * (z ** (-delay_ticks))[:, None]


def history(z: Complex, coeffs: NDArray[np.float64], offset: int = 0) -> Complex:
    """sum_j coeffs[n, j-1] z^-(offset + j), j = 1..l, for each row n of ``coeffs`` (N, l):
    a command history's weights in z, one column per law."""
    j = np.arange(1, coeffs.shape[1] + 1)
    return (z[:, None] ** -(offset + j)) @ coeffs.T


def numerator(k: NDArray[np.float64], h_sum: Complex, tp: Complex, comm_ticks: int,
              z: Complex) -> Complex:
    """N(z) for laws ``k`` (N, 5), their predecessor-history sums ``h_sum`` (W, N) and the
    predecessor's plant response ``tp`` (W, 3): independent of the follower's plant."""
    zc = (z ** (-comm_ticks))[:, None]
    return (np.outer(tp[:, 0], k[:, 0]) + zc * (np.outer(tp[:, 1], k[:, 2])
                                                + np.outer(tp[:, 2], k[:, 4])) + h_sum)


def denominator(k: NDArray[np.float64], g_sum: Complex, tf: Complex) -> Complex:
    """D(z) for laws ``k`` (N, 5) with their own-history sums ``g_sum`` (W, N) and the
    follower's plant response ``tf`` (W, 3)."""
    return (1.0 - g_sum + np.outer(tf[:, 0], k[:, 0]) - np.outer(tf[:, 1], k[:, 1])
            - np.outer(tf[:, 2], k[:, 3]))


def speed_ratio(num: Complex, den: Complex, tf: Complex, tp: Complex) -> Complex:
    """G_i = T_i,v N / (D T_{i-1},v): (W, N)."""
    return (tf[:, 1] / tp[:, 1])[:, None] * num / den


@dataclass(frozen=True)
class Loop:
    """One follower as the daemon runs it: its law (from its config), its actuator and its
    predecessor's as they are (which may differ from what the law assumes), D_c in ticks."""

    law: LawParams
    tau: float  # s, the follower's actuator
    delay_ticks: int
    tau_prev: float  # s, the predecessor's actuator
    prev_delay_ticks: int
    comm_ticks: int

    @classmethod
    def of(cls, cfg: VehicleConfig, comm: bool = True) -> Loop:
        return cls(law_params(cfg), cfg.ego.tau, cfg.ego.delay_ticks, cfg.preceding.tau,
                   cfg.preceding.delay_ticks, cfg.comm_delay_ticks if comm else 0)


def g_exact(loop: Loop, w: NDArray[np.float64]) -> Complex:
    """G_i(e^{j w Ts}), the predecessor's speed to the follower's, at the ticks."""
    ts = loop.law.ts
    z = np.exp(1j * np.asarray(w, dtype=float) * ts)
    gains = predictor_gains(loop.law)
    k = gains.K[None, :]
    tf = plant_response(loop.tau, ts, loop.delay_ticks, z)
    tp = plant_response(loop.tau_prev, ts, loop.prev_delay_ticks, z)
    num = numerator(k, history(z, gains.h[None, :], loop.comm_ticks), tp, loop.comm_ticks, z)
    den = denominator(k, history(z, gains.g[None, :]), tf)
    return speed_ratio(num, den, tf, tp)[:, 0]


def closed_loop_matrix(loop: Loop) -> NDArray[np.float64]:
    """The follower's own loop at the ticks, predecessor at rest: state [p, v, a] and its
    last l_i commands (newest first); the command of the tick is the law's output."""
    ts = loop.law.ts
    gains = predictor_gains(loop.law)
    k = gains.K
    phi, gam = discretise(loop.tau, ts)
    n_hist = max(gains.ego_len, loop.delay_ticks)
    n = 3 + n_hist
    # u[k] = F . state[k]: K on (-p, v, a) of the follower, g on its command history
    f = np.zeros(n)
    f[0], f[1], f[2] = -k[0], k[1], k[3]
    f[3:3 + gains.ego_len] += gains.g
    a = np.zeros((n, n))
    a[:3, :3] = phi
    if loop.delay_ticks == 0:
        a[:3] += np.outer(gam, f)  # the plant takes this tick's command
    else:
        a[:3, 3 + loop.delay_ticks - 1] += gam  # u[k - l]: the oldest the history holds
    if n_hist:
        a[3] = f  # the newest command: this tick's
        for j in range(1, n_hist):
            a[3 + j, 3 + j - 1] = 1.0
    return a


def sup_exact(loop: Loop, points: int = 4000) -> tuple[float, float]:
    """sup_w |G_i| on a fine grid to Nyquist, refined around the peak."""
    w = omega_grid(loop.law.ts, points)[1:]
    mag = np.abs(g_exact(loop, w))
    n = int(np.argmax(mag))
    lo, hi = w[max(n - 1, 0)], w[min(n + 1, w.size - 1)]
    at_fine, fine = refine_peak(lambda x: np.abs(g_exact(loop, x)), lo, hi, rounds=1)
    best, at = (fine, at_fine) if fine > mag[n] else (float(mag[n]), float(w[n]))
    return (best, at) if best > 1.0 else (1.0, 0.0)  # |G(1)| = 1: the sup is at least that
