"""Longitudinal vehicle dynamics (dy1)-(dy3), exactly discretised at the plant step.

Per vehicle the state is [x, v, a] (position of the front bumper, speed, acceleration) with
a' = (u(t - D) - a) / tau. The input delay lives in a DelayLine in front of the plant, so the
plant itself sees the delayed input, held constant over each plant step (the setpoint changes
only at tick boundaries, which are whole plant steps). The discretisation is exact for that.
Spacing s_i = x_{i-1} - x_i - length_{i-1}.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

SERIES_BELOW = 0.5  # dt / tau: below it the lag's remainders are summed as series


def lag_matrices(tau: float) -> tuple[Array, Array]:
    a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0 / tau]])
    b = np.array([0.0, 0.0, 1.0 / tau])
    return a, b


def discretise(tau: float, dt: float) -> tuple[Array, Array]:
    """Phi = e^{A dt}, Gamma = int_0^dt e^{A s} ds B of the lag plant [x, v, a], in closed
    form (the tests hold it to Van Loan's ``expm`` of [[A, B], [0, 0]] dt).

    With e = e^{-dt/tau}: a(dt) = e a + (1 - e) u, v(dt) = v + tau (1 - e) a + (dt - tau (1 - e)) u,
    x(dt) = x + dt v + (tau dt - tau^2 (1 - e)) a + (dt^2/2 - tau dt + tau^2 (1 - e)) u;
    1 - e comes from ``expm1``, so a plant step far shorter than tau keeps its digits.
    """
    x = dt / tau
    one_minus_e = -math.expm1(-x)  # 1 - e^{-x}
    r2, r3 = _lag_remainders(x)
    phi = np.array([[1.0, dt, tau * tau * r2],
                    [0.0, 1.0, tau * one_minus_e],
                    [0.0, 0.0, 1.0 - one_minus_e]])
    gam = np.array([tau * tau * r3, tau * r2, one_minus_e])
    return phi, gam


def _lag_remainders(x: float) -> tuple[float, float]:
    """x - (1 - e^{-x}) and x^2/2 - x + (1 - e^{-x}): the series' tails from x^2/2 and x^3/6,
    summed term by term for small x, where the differences would cancel to a few digits."""
    if x > SERIES_BELOW:
        one_minus_e = -math.expm1(-x)
        return x - one_minus_e, x * x / 2.0 - x + one_minus_e
    term, r2, r3 = x, 0.0, 0.0  # term = (-1)^(k+1) x^k / k!
    for k in range(2, 24):
        term *= -x / k
        r2 -= term
        if k >= 3:
            r3 += term
    return r2, r3


class Platoon:
    """N vehicles' [x, v, a], advanced by whole plant steps under piecewise-constant inputs."""

    def __init__(self, taus: list[float], dt: float, max_steps: int) -> None:
        self.dt = dt
        self.n = len(taus)
        phis, gams = zip(*(discretise(t, dt) for t in taus), strict=True)
        phi = np.stack(phis)  # (n,3,3)
        gam = np.stack(gams)  # (n,3)
        # powers Phi^j and accumulated input maps sum_{m<j} Phi^m Gamma, j = 1..max_steps
        self._phi_pow = np.empty((max_steps, self.n, 3, 3))
        self._gam_acc = np.empty((max_steps, self.n, 3))
        p, g = phi.copy(), gam.copy()
        for j in range(max_steps):
            self._phi_pow[j], self._gam_acc[j] = p, g
            g = np.einsum("nij,nj->ni", phi, g) + gam
            p = np.einsum("nij,njk->nik", phi, p)
        # the same maps as plain floats, for ``advance_end``: Phi^j's non-trivial entries, then
        # the accumulated input map (Phi^j is unit upper triangular but for a' = p22 a)
        self._end_maps = [
            [(p[0][1], p[0][2], p[1][2], p[2][2], g[0], g[1], g[2])
             for p, g in zip(pj, gj, strict=True)]
            for pj, gj in zip(self._phi_pow.tolist(), self._gam_acc.tolist(), strict=True)]
        self.state = np.zeros((self.n, 3))

    def set_state(self, x: Array, v: Array, a: Array) -> None:
        self.state = np.stack([x, v, a], axis=1).astype(float)

    def advance(self, u: Array, steps: int) -> Array:
        """Apply inputs ``u`` (one per vehicle) for ``steps`` plant steps; states after each.

        A vehicle does not roll backwards: at standstill a braking command holds it, with no
        acceleration, as the drive-by-wire's brakes would.
        """
        # stacked 3x3 products: half an einsum's cost at this size
        traj = (self._phi_pow[:steps] @ self.state[:, :, None])[..., 0]
        traj += self._gam_acc[:steps] * u[:, None]
        if traj[:, :, 1].min() < 0.0:
            traj = self._advance_stepwise(u, steps)
        self.state = traj[-1].copy()
        return traj

    def advance_end(self, u: list[float], steps: int) -> None:
        """As ``advance``, keeping only the state after the last step (the simulator's tick).

        Under the lag |a| never exceeds max(|a_0|, |u|), so v stays above v_0 minus that times
        the interval: when no vehicle can reach standstill within it, the one power of Phi the
        last step needs is enough, in plain floats (on a handful of vehicles numpy's cost per
        call is most of the work); otherwise the whole trajectory is checked as ``advance``
        does.
        """
        h = steps * self.dt
        end = []
        for (x, v, a), w, (p01, p02, p12, p22, g0, g1, g2) in zip(
                self.state.tolist(), u, self._end_maps[steps - 1], strict=True):
            if v <= max(abs(a), abs(w)) * h:
                self.advance(np.array(u, dtype=float), steps)
                return
            # the rows of Phi^steps [x v a] + Gamma_acc u, summed in matmul's order
            end.append([x + p01 * v + p02 * a + g0 * w, v + p12 * a + g1 * w,
                        p22 * a + g2 * w])
        self.state = np.array(end)

    def _advance_stepwise(self, u: Array, steps: int) -> Array:
        traj = np.empty((steps, self.n, 3))
        x = self.state
        for j in range(steps):
            nxt = self._phi_pow[0] @ x[:, :, None]
            nxt = nxt[:, :, 0] + self._gam_acc[0] * u[:, None]
            held = nxt[:, 1] < 0.0
            nxt[held] = np.column_stack([x[held, 0], np.zeros(held.sum()), np.zeros(held.sum())])
            traj[j] = x = nxt
        return traj


class DelayLine:
    """A pure delay of ``n`` samples: what goes in comes out ``n`` pushes later."""

    __slots__ = ("_q",)

    def __init__(self, n: int, initial: float = 0.0) -> None:
        self._q: deque[float] = deque([initial] * n)

    def push(self, value: float) -> float:
        self._q.append(value)
        return self._q.popleft()

    def __len__(self) -> int:
        return len(self._q)


class ExactPlatoon:
    """N vehicles' [x, v, a] in closed form between input changes, for the event-driven HIL.

    Each vehicle's actuator command is piecewise constant; a command given at time t acts on
    the plant from t + D_i (the input delay). Between two such instants (dy1)-(dy3) is linear
    with a constant input, so with e = exp(-h / tau) and d = a - u, after h seconds

        a' = u + d e,   v' = v + u h + d tau (1 - e),
        x' = x + v h + u h^2 / 2 + d tau (h - tau (1 - e)),

    no fixed step, and exact at any instant. The vehicles are independent, so each is taken
    from its own input change to the next in plain floats: on a handful of vehicles numpy's
    cost per call was most of the HIL's plant time, every interval split at every vehicle's
    change. A vehicle does not roll backwards (as ``Platoon``): at rest, a braking command
    holds it with no acceleration, and an interval in which a vehicle would reverse is re-run
    in ``hold_step`` steps with ``Platoon``'s rule, so both plants stop a vehicle alike.
    """

    def __init__(self, taus: list[float], delays: list[float], hold_step: float) -> None:
        self.n = len(taus)
        self.tau = list(map(float, taus))
        self.delay = list(map(float, delays))
        self.hold_step = hold_step
        self.t = 0.0
        self.state = np.zeros((self.n, 3))
        self.u = np.zeros(self.n)  # the input acting on each plant now
        self._pending: list[deque[tuple[float, float]]] = [deque() for _ in range(self.n)]
        self.late_commands = 0  # given after their effective time had passed (never, if used right)

    def set_state(self, x: Array, v: Array, a: Array, t: float = 0.0) -> None:
        self.state = np.stack([x, v, a], axis=1).astype(float)
        self.t = t

    def command(self, i: int, t: float, value: float) -> None:
        """Vehicle i's actuator is commanded ``value`` from time ``t`` (before its delay)."""
        when = t + self.delay[i]
        if when < self.t:
            self.late_commands += 1
            when = self.t
        self._pending[i].append((when, value))

    def next_change(self) -> float:
        return min((q[0][0] for q in self._pending if q), default=math.inf)

    def advance_to(self, t: float) -> None:
        """Integrate exactly to time ``t``, switching each input at its effective instant."""
        state, inputs = self.state, self.u
        for i, q in enumerate(self._pending):
            x, v, a = state[i].tolist()
            u, tau, at = float(inputs[i]), self.tau[i], self.t
            while q and q[0][0] <= t:
                when, value = q.popleft()
                x, v, a = self._flow(x, v, a, u, tau, when - at)
                at, u = when, value
            x, v, a = self._flow(x, v, a, u, tau, t - at)
            state[i] = (x, v, a)
            inputs[i] = u
        self.t = max(self.t, t)

    def _flow(self, x: float, v: float, a: float, u: float, tau: float, h: float
              ) -> tuple[float, float, float]:
        if h <= 0.0:
            return x, v, a
        if v <= 0.0 and u <= 0.0:  # at rest, held by a braking (or zero) command
            return x, 0.0, 0.0
        nxt = _closed_form(x, v, a, u, tau, h)
        if nxt[1] < 0.0 or _dips_below_zero(x, v, a, u, tau, h):
            return self._hold_stepwise(x, v, a, u, tau, h)
        return nxt

    def _hold_stepwise(self, x: float, v: float, a: float, u: float, tau: float, h: float
                       ) -> tuple[float, float, float]:
        steps = max(1, math.ceil(h / self.hold_step - 1e-9))
        dt = h / steps
        for _ in range(steps):
            nx, nv, na = _closed_form(x, v, a, u, tau, dt)
            x, v, a = (x, 0.0, 0.0) if nv < 0.0 else (nx, nv, na)
        return x, v, a


def _closed_form(x: float, v: float, a: float, u: float, tau: float, h: float
                 ) -> tuple[float, float, float]:
    e = math.exp(-h / tau)
    d = a - u
    one_e = tau * (1.0 - e)
    return (x + v * h + 0.5 * u * h * h + d * tau * (h - one_e), v + u * h + d * one_e,
            u + d * e)


def _dips_below_zero(x: float, v: float, a: float, u: float, tau: float, h: float) -> bool:
    """Whether v reaches a minimum below zero inside (0, h): where a braking vehicle's
    acceleration turns positive (a < 0 < u) before the interval ends."""
    if not (a < 0.0 < u):
        return False
    s = tau * math.log(-(a - u) / u)
    return 0.0 < s < h and _closed_form(x, v, a, u, tau, s)[1] < 0.0
