"""Identification of a vehicle's actuation: first-order lag plus dead time, from a log.

The paper's model of the drive-by-wire and powertrain is a' = (K u(t - D) - a) / tau with
unit gain K = 1. Given the commanded accelerations u (the setpoints, held between frames)
and the measured ones a (the IMU), this finds D, tau and K:

1. scan D at sub-tick resolution (SCAN_STEP) and, for each, fit tau on a grid (K in closed
   form: the output is linear in it), keeping the best D;
2. refine D to the millisecond around it, tau by a bounded scalar search;
3. minimise the output error over (D, tau, K) together (``scipy.optimize.least_squares``).
   An output-error fit compares the simulated response with the measurement, so IMU noise
   does not bias it the way it biases an equation-error (ARX) fit.

The model is simulated exactly on a GRID-second grid (zero-order hold, a first-order lag
has a closed form per step), once per lag: a delay only shifts the response, and a delay
between two grid points interpolates the two neighbouring shifts. Confidence intervals come
from the Jacobian at the optimum (95 %, residuals taken as independent: with coloured
residuals they are optimistic).

Pure: arrays in, a ``Fit`` out; reading logs and writing configs is the command's part.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize, signal

from .errors import CaccError

GRID = 0.001  # s, the model's integration step
SCAN_STEP = 0.005  # s between the delays of the first scan: half a 10 ms tick
DELAY_MAX = 2.0  # s, the longest delay looked for (openpilot's cars: 0.05-0.5 s)
TAUS = np.geomspace(0.01, 3.0, 24)  # s, the lag grid of the scan
TAU_BOUNDS = (0.005, 5.0)  # s
MIN_SPAN = 20.0  # s of engaged log after the longest delay looked for
MIN_STD = 0.05  # m/s^2: a setpoint that varies less than this excites nothing
SATURATED = 0.9  # fraction of setpoints at a limit above which the actuator tells nothing
GAIN_TOLERANCE = 0.05  # |K - 1| beyond this contradicts the paper's unit gain
Z95 = 1.959964  # two-sided 95 % normal quantile


class IdentifyError(CaccError):
    """The log cannot identify the actuation: one line saying why."""


@dataclass(frozen=True)
class Record:
    """What a log gives: setpoint times and values (engaged only), IMU times and values."""

    t_cmd: np.ndarray  # s
    u: np.ndarray  # m/s^2
    t_meas: np.ndarray  # s
    a: np.ndarray  # m/s^2


@dataclass(frozen=True)
class Fit:
    delay: float  # s
    tau: float  # s
    gain: float
    delay_ci: tuple[float, float]
    tau_ci: tuple[float, float]
    gain_ci: tuple[float, float]
    vaf: float  # %, variance of the measurement the model accounts for
    residual_rms: float  # m/s^2
    samples: int  # IMU samples compared
    span: float  # s of log compared
    t: np.ndarray  # s, the compared samples' times
    measured: np.ndarray
    modelled: np.ndarray

    @property
    def unit_gain(self) -> bool:
        return abs(self.gain - 1.0) <= GAIN_TOLERANCE


def excitation_problem(rec: Record, accel_min: float, accel_max: float) -> str | None:
    """Why ``rec`` cannot identify anything, or None."""
    if rec.u.size == 0:
        return "no engaged setpoints (the controller never drove the actuator)"
    if rec.a.size == 0:
        return "no IMU_ACCEL frames: nothing measured the response"
    span = min(rec.t_cmd[-1], rec.t_meas[-1]) - rec.t_cmd[0] - DELAY_MAX
    if span < MIN_SPAN:
        return (f"too short: {span + DELAY_MAX:.1f} s engaged, identification needs "
                f"{MIN_SPAN + DELAY_MAX:g} s")
    at_limit = np.mean((rec.u <= accel_min + 1e-3) | (rec.u >= accel_max - 1e-3))
    if at_limit > SATURATED:
        return (f"the setpoint sits at an acceleration limit {at_limit:.0%} of the time: "
                "a saturated actuator shows no lag")
    if float(np.std(rec.u)) < MIN_STD:
        return (f"poor excitation: the setpoint varies by {float(np.std(rec.u)):.3f} m/s^2 "
                f"(std), at least {MIN_STD} is needed (a constant setpoint shows no lag)")
    return None


class _Problem:
    """The data on the model's grid, and the simulated response for any (D, tau, K).

    The model starts when the first setpoint acts, at t0 + D, from the acceleration the IMU
    measured then; from there on every input acting is one of the log's setpoints. Its
    response is the zero-state response y0 of the lag to the setpoints from t0, shifted by
    D, plus the decay of that initial acceleration."""

    def __init__(self, rec: Record) -> None:
        self.t0 = rec.t_cmd[0]
        end = min(rec.t_cmd[-1], rec.t_meas[-1])
        self.grid = self.t0 + np.arange(0.0, end - self.t0, GRID)
        keep = (rec.t_meas >= self.t0 + DELAY_MAX) & (rec.t_meas <= self.grid[-1])
        self.t = rec.t_meas[keep]
        self.a = rec.a[keep]
        self.at = np.rint((self.t - self.t0) / GRID).astype(int)
        idx = np.searchsorted(rec.t_cmd, self.grid, side="right") - 1
        self.u_grid = rec.u[np.maximum(idx, 0)]  # the setpoints, held, from t0
        self.t_all, self.a_all = rec.t_meas, rec.a
        self._y0: dict[float, np.ndarray] = {}

    def y0(self, tau: float) -> np.ndarray:
        """Zero-state response of the unit-gain lag to the held setpoints, on the grid."""
        if tau not in self._y0:
            if len(self._y0) > 256:
                self._y0.clear()
            phi = math.exp(-GRID / tau)
            self._y0[tau] = signal.lfilter([0.0, 1.0 - phi], [1.0, -phi], self.u_grid)
        return self._y0[tau]

    def parts(self, delay: float, tau: float) -> tuple[np.ndarray, np.ndarray]:
        """(free, forced) at the samples: the initial acceleration's decay and the unit
        response to u(t - delay), the delay between grid points interpolated."""
        lo = math.floor(delay / GRID + 1e-9)
        f = delay / GRID - lo
        y = self.y0(tau)
        forced = y[self.at - lo] * (1.0 - f)
        if f > 1e-9:
            forced += y[self.at - lo - 1] * f
        a_start = float(np.interp(self.t0 + delay, self.t_all, self.a_all))
        free = a_start * np.exp(-(self.t - self.t0 - delay) / tau)
        return free, forced

    def best_gain(self, delay: float, tau: float) -> tuple[float, float]:
        """(K, residual sum of squares) with K in closed form for this delay and lag."""
        free, y = self.parts(delay, tau)
        r = self.a - free
        den = float(y @ y)
        k = float(y @ r) / den if den > 0 else 1.0
        e = r - k * y
        return k, float(e @ e)

    def residuals(self, p: np.ndarray) -> np.ndarray:
        delay, tau, k = (float(x) for x in p)
        free, y = self.parts(delay, tau)
        return self.a - free - k * y


def identify(rec: Record) -> Fit:
    """D, tau and K of ``rec`` (checked by ``excitation_problem`` first)."""
    pb = _Problem(rec)
    if pb.t.size < 100:
        raise IdentifyError(f"only {pb.t.size} IMU samples after the first {DELAY_MAX:g} s "
                            "of engagement: too few to fit")
    delay, tau = _scan(pb)
    delay, tau = _refine(pb, delay, tau)
    k, _ = pb.best_gain(delay, tau)
    sol = optimize.least_squares(
        pb.residuals, np.array([delay, tau, k]),
        bounds=([0.0, TAU_BOUNDS[0], 0.05], [DELAY_MAX, TAU_BOUNDS[1], 20.0]),
        x_scale=[0.01, 0.01, 0.01], diff_step=[1e-4, 1e-3, 1e-4])
    return _fit(pb, sol)


def _scan(pb: _Problem) -> tuple[float, float]:
    """The best (D, tau) on the coarse grids."""
    best = (math.inf, 0.0, TAUS[0])
    for delay in np.arange(0.0, DELAY_MAX + 1e-9, SCAN_STEP):
        for tau in TAUS:
            _, sse = pb.best_gain(float(delay), float(tau))
            if sse < best[0]:
                best = (sse, float(delay), float(tau))
    return best[1], best[2]


def _refine(pb: _Problem, delay: float, tau: float) -> tuple[float, float]:
    """D to GRID around the scan's, tau by a bounded search; then a parabola through the
    cost at the best delay and its neighbours places D between grid points (lagd's peak
    refinement)."""

    def best_tau(d: float) -> tuple[float, float]:
        r = optimize.minimize_scalar(lambda x: pb.best_gain(d, math.exp(x))[1],
                                     bounds=(math.log(TAU_BOUNDS[0]), math.log(TAU_BOUNDS[1])),
                                     method="bounded", options={"xatol": 1e-4})
        return math.exp(float(r.x)), float(r.fun)

    steps = round(SCAN_STEP / GRID)
    delays = [max(0.0, delay + i * GRID) for i in range(-steps, steps + 1)]
    costs = {d: best_tau(d) for d in sorted(set(delays))}
    d = min(costs, key=lambda x: costs[x][1])
    lo, hi = d - GRID, d + GRID
    if lo in costs and hi in costs:
        c0, c1, c2 = costs[lo][1], costs[d][1], costs[hi][1]
        curv = c0 - 2 * c1 + c2
        if curv > 0:
            d = d + 0.5 * GRID * (c0 - c2) / curv
    return d, best_tau(d)[0]


def _fit(pb: _Problem, sol: optimize.OptimizeResult) -> Fit:
    delay, tau, k = (float(x) for x in sol.x)
    e = sol.fun
    dof = max(1, e.size - 3)
    s2 = float(e @ e) / dof
    try:
        cov = np.linalg.inv(sol.jac.T @ sol.jac) * s2
        half = Z95 * np.sqrt(np.maximum(np.diag(cov), 0.0))
    except np.linalg.LinAlgError:
        half = np.full(3, np.inf)
    modelled = pb.a - e
    var = float(np.var(pb.a))
    return Fit(delay=delay, tau=tau, gain=k,
               delay_ci=(delay - half[0], delay + half[0]), tau_ci=(tau - half[1], tau + half[1]),
               gain_ci=(k - half[2], k + half[2]),
               vaf=100.0 * (1.0 - float(np.var(e)) / var) if var > 0 else 0.0,
               residual_rms=float(np.sqrt(np.mean(e * e))), samples=int(e.size),
               span=float(pb.t[-1] - pb.t[0]), t=pb.t, measured=pb.a, modelled=modelled)
