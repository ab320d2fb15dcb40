"""Longitudinal vehicle dynamics (dy1)-(dy3), exactly discretised at the plant step.

Per vehicle the state is [x, v, a] (position of the front bumper, speed, acceleration) with
a' = (u(t - D) - a) / tau. The input delay lives in a DelayLine in front of the plant, so the
plant itself sees the delayed input, held constant over each plant step (the setpoint changes
only at tick boundaries, which are whole plant steps). The discretisation is exact for that.
Spacing s_i = x_{i-1} - x_i - length_{i-1}.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

Array = NDArray[np.float64]


def lag_matrices(tau: float) -> tuple[Array, Array]:
    a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0 / tau]])
    b = np.array([0.0, 0.0, 1.0 / tau])
    return a, b


def discretise(tau: float, dt: float) -> tuple[Array, Array]:
    """Phi = e^{A dt}, Gamma = int_0^dt e^{A s} ds B (Van Loan)."""
    a, b = lag_matrices(tau)
    block = np.zeros((4, 4))
    block[:3, :3] = a
    block[:3, 3] = b
    e = expm(block * dt)
    return e[:3, :3], e[:3, 3]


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
        self.state = np.zeros((self.n, 3))

    def set_state(self, x: Array, v: Array, a: Array) -> None:
        self.state = np.stack([x, v, a], axis=1).astype(float)

    def advance(self, u: Array, steps: int) -> Array:
        """Apply inputs ``u`` (one per vehicle) for ``steps`` plant steps; states after each.

        A vehicle does not roll backwards: at standstill a braking command holds it, with no
        acceleration, as the drive-by-wire's brakes would.
        """
        traj = (np.einsum("snij,nj->sni", self._phi_pow[:steps], self.state)
                + self._gam_acc[:steps] * u[None, :, None])
        if np.any(traj[:, :, 1] < 0.0):
            traj = self._advance_stepwise(u, steps)
        self.state = traj[-1].copy()
        return traj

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
