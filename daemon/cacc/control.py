"""The controller tick step shared by the offline simulator and the daemon.

``control_step(controller, state, inputs) -> (state, command)``: no I/O, no clock, no logging.
The state's rings are updated in place and the same object is returned.

History rules (the predictor is only as good as its memory of what the actuator received):

* The ego ring holds, for every Ts slot, the command the drive-by-wire actually held during
  that slot: the clamped, rate-limited value that was sent. When a slot's command could not be
  computed or sent (a missed tick, a failed send) the actuator kept the previous setpoint, so
  the previous value is recorded again (``hold_slot``).
* The predecessor ring is indexed by the sender's tick number. A sample that never arrives is
  filled with the latest earlier sample (zero-order hold in sequence) and counted; a late sample
  that arrives after its slot was filled replaces the filler. Samples not yet received hold
  the newest one, and the first sample after (re)gaining V2V stands for the unknown past.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from .config import VehicleConfig
from .predictor import LawParams, PredictorGains, Vector, predictor_gains


class Law(IntEnum):
    PREDICTOR = 0  # CACC: eq. (8) with V2V
    NOMINAL = 1  # (CLN), delay-free: the paper's comparison
    ACC = 2  # fallback: own-delay predictor, radar-derived preceding speed, no V2V terms
    HOLD = 3  # no law: the caller supplies the target (safe stop, off)


@dataclass(frozen=True)
class Envelope:
    accel_min: float  # m/s^2
    accel_max: float  # m/s^2
    max_step: float  # m/s^2 per tick, jerk_max * Ts

    def limit(self, raw: float, previous: float) -> float:
        # the jerk limit first, the range last: a previous command outside the range (the
        # measured acceleration a bumpless engage starts from) must not drag the output out.
        # Comparisons, not min/max: this runs every tick of every vehicle (a third the cost)
        u = raw
        if u < previous - self.max_step:
            u = previous - self.max_step
        elif u > previous + self.max_step:
            u = previous + self.max_step
        if u < self.accel_min:
            return self.accel_min
        return self.accel_max if u > self.accel_max else u


UNLIMITED = Envelope(-math.inf, math.inf, math.inf)


class CommandRing:
    """The last ``n`` values, readable newest first as one contiguous array.

    Each value is written twice, ``n`` apart, so the window never wraps.
    """

    __slots__ = ("_buf", "_n", "_pos")

    def __init__(self, n: int, initial: float = 0.0) -> None:
        self._n = n
        self._buf = np.full(2 * n, initial)
        self._pos = 0

    def push(self, value: float) -> None:
        if self._n == 0:
            return
        self._pos = (self._pos - 1) % self._n
        self._buf[self._pos] = value
        self._buf[self._pos + self._n] = value

    def window(self) -> Vector:
        return self._buf[self._pos : self._pos + self._n]

    def replace_newest(self, value: float) -> None:
        if self._n:
            self._buf[self._pos] = self._buf[self._pos + self._n] = value

    @property
    def size(self) -> int:
        return self._n

    @property
    def newest(self) -> float:
        return float(self._buf[self._pos]) if self._n else 0.0


class PredecessorHistory:
    """u_{i-1} placed by the sender's (unwrapped) tick number.

    ``window(n)`` gives u[n-1], u[n-2], .. u[n-l], newest first, the samples eq. (8) sums at the
    receiver's tick whose current predecessor index is n.
    """

    __slots__ = ("_buf", "_latest", "_n", "_offsets", "_size", "filled_count")

    def __init__(self, n: int, initial: float = 0.0, span: int = 256) -> None:
        self._n = n
        self._size = max(span, 2 * n + 2)
        # slot seq % size, written twice (size apart) so a window is a slice that never wraps
        self._buf = np.full(2 * self._size, initial)
        self._latest: int | None = None  # newest sender tick received
        self._offsets = np.arange(1, n + 1, dtype=np.int64)
        self.filled_count = 0

    @property
    def latest(self) -> int | None:
        return self._latest

    def reset(self, initial: float = 0.0) -> None:
        self._buf[:] = initial
        self._latest = None

    def _put(self, seq: int, value: float) -> None:
        i = seq % self._size
        self._buf[i] = self._buf[i + self._size] = value

    def place(self, seq: int, value: float) -> None:
        """Store the sender's u at its tick ``seq``; fill any gap since the newest sample.

        The first sample after a reset also stands for the unknown past before it.
        """
        latest = self._latest
        if latest is not None and seq == latest + 1:  # the usual case: the next in sequence
            self._put(seq, value)
            self._latest = seq
            return
        if latest is None:
            self._buf[:] = value
        else:
            if seq <= latest - self._size:
                return  # too old to matter
            hold = float(self._buf[latest % self._size])
            for gap in range(latest + 1, min(seq, latest + self._size)):
                self._put(gap, hold)
                self.filled_count += 1
        self._put(seq, value)
        if latest is None or seq > latest:
            self._latest = seq

    def window(self, current: int) -> Vector:
        latest = self._latest
        if latest is None or latest >= current - 1:  # all received: a reversed slice
            start = (current - self._n) % self._size
            return self._buf[start + self._n - 1 : (start - 1 if start else None) : -1]
        seqs = current - self._offsets
        vals = self._buf[seqs % self._size]
        vals[seqs > latest] = self._buf[latest % self._size]  # not received yet: hold the newest
        return vals


@dataclass(frozen=True)
class Controller:
    """Everything immutable a vehicle's step needs, computed once at start-up."""

    cacc: PredictorGains
    acc: PredictorGains
    standstill: float  # m, r_i
    envelope: Envelope
    # the K rows as plain floats, for the five-term products of every tick
    k_cacc: tuple[float, ...] = ()
    k_acc: tuple[float, ...] = ()
    k_nominal: tuple[float, ...] = ()

    @property
    def ego_len(self) -> int:
        return self.cacc.ego_len

    @property
    def pred_len(self) -> int:
        return self.cacc.pred_len


def law_params(cfg: VehicleConfig, fallback: bool = False) -> LawParams:
    g = cfg.fallback if fallback else cfg.gains
    return LawParams(
        tau=cfg.ego.tau, tau_prev=cfg.preceding.tau, ts=cfg.ts,
        delay_ticks=cfg.ego.delay_ticks, prev_delay_ticks=cfg.preceding.delay_ticks,
        alpha=g.alpha, b=g.b, c=g.c, headway=g.headway, use_predecessor=not fallback,
    )


def build_controller(cfg: VehicleConfig, limited: bool = True) -> Controller:
    cacc = predictor_gains(law_params(cfg))
    acc = predictor_gains(law_params(cfg, fallback=True))
    lim = cfg.limits
    env = Envelope(lim.accel_min, lim.accel_max, lim.jerk_max * cfg.ts) if limited else UNLIMITED
    return Controller(cacc=cacc, acc=acc, standstill=cfg.gains.standstill,
                      envelope=env, k_cacc=_floats(cacc.K), k_acc=_floats(acc.K),
                      k_nominal=_floats(cacc.k))


def _floats(v: Vector) -> tuple[float, ...]:
    return tuple(float(x) for x in v)


@dataclass
class ControllerState:
    ego: CommandRing
    pred: PredecessorHistory
    command: float = 0.0  # the last command the actuator holds
    limited_ticks: int = 0  # ticks where the envelope changed the law's value

    def hold_slot(self) -> None:
        """Record a slot in which no new command reached the actuator."""
        self.ego.push(self.command)


def initial_state(ctrl: Controller) -> ControllerState:
    return ControllerState(ego=CommandRing(ctrl.ego_len), pred=PredecessorHistory(ctrl.pred_len))


def engage(state: ControllerState, accel: float, envelope: Envelope) -> None:
    """Start the law bumplessly from the measured acceleration (clamped into the range).

    While disengaged the driver, not our setpoint, drove the actuator: its history becomes
    the measured acceleration, and so does the command the first tick's jerk limit starts from.
    """
    start = min(max(accel, envelope.accel_min), envelope.accel_max)
    state.ego = CommandRing(state.ego.size, initial=start)
    state.command = start


class StepInputs(NamedTuple):
    """Sampled measurements of one tick; the predecessor's values are as received by V2V.

    A named tuple: immutable like a frozen dataclass, and built in a third of its time (one is
    made per vehicle per tick)."""

    spacing: float  # m
    speed: float  # m/s
    pred_speed: float  # m/s, V2V (CACC) or radar-derived (ACC)
    accel: float  # m/s^2
    pred_accel: float  # m/s^2, V2V; ignored by the ACC law
    pred_index: int  # predecessor tick number current at this tick
    law: Law = Law.PREDICTOR
    target: float = 0.0  # m/s^2, used by Law.HOLD
    envelope: Envelope | None = None  # overrides the controller's when given


def _dot5(k: tuple[float, ...], x: StepInputs, standstill: float, pred_accel: float) -> float:
    # five terms: plain floats beat a numpy dot at this size
    return (k[0] * (x.spacing - standstill) + k[1] * x.speed + k[2] * x.pred_speed
            + k[3] * x.accel + k[4] * pred_accel)


def law_value(ctrl: Controller, state: ControllerState, x: StepInputs) -> float:
    """The raw law output, before the envelope."""
    if x.law is Law.PREDICTOR:
        g = ctrl.cacc
        u = _dot5(ctrl.k_cacc, x, ctrl.standstill, x.pred_accel)
        if g.ego_len:
            u += float(g.g.dot(state.ego.window()))  # ndarray.dot: half the cost of @ here
        if g.pred_len:
            u += float(g.h.dot(state.pred.window(x.pred_index)))
        return u
    if x.law is Law.ACC:
        u = _dot5(ctrl.k_acc, x, ctrl.standstill, 0.0)
        return u + float(ctrl.acc.g.dot(state.ego.window())) if ctrl.acc.ego_len else u
    if x.law is Law.NOMINAL:
        return _dot5(ctrl.k_nominal, x, ctrl.standstill, x.pred_accel)
    return x.target


def control_step(
    ctrl: Controller, state: ControllerState, x: StepInputs
) -> tuple[ControllerState, float]:
    """One tick: law, envelope, history. A non-finite law output holds the previous command.

    Updates ``state`` in place (its histories are ring buffers) and returns it with the
    command."""
    raw = law_value(ctrl, state, x)
    env = x.envelope or ctrl.envelope
    if not math.isfinite(raw):
        raw = state.command
    u = env.limit(raw, state.command)
    if u != raw:
        state.limited_ticks += 1
    state.command = u
    state.ego.push(u)
    return state, u
