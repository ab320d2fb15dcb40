"""Offline platoon simulator: no bus, deterministic, the daemon's own control step.

Vehicle 0 leads with the scenario's command profile; each follower runs ``control_step`` at Ts
on sampled measurements (ZOH), its command passes through an exact delay of D_i, the plant is
integrated exactly at the plant step, and the predecessor's v, a and u reach the follower after
its communication delay D_c. Before t = 0 every command is zero (the paper's u_i(s) = 0), and
the driver's engage and brake act at the ticks the bench's daemons see them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .contract import Codec
from .control import (
    Controller,
    ControllerState,
    Law,
    StepInputs,
    build_controller,
    control_step,
    engage,
    initial_state,
)
from .plant import DelayLine, Platoon
from .scenario import DRIVER_BRAKE, Scenario


@dataclass(frozen=True)
class SimResult:
    """Samples at every tick k (t = k Ts), vehicle 0 is the leader."""

    scenario: Scenario
    controller: str
    t: np.ndarray  # (K,)
    x: np.ndarray  # (K, N+1) m
    v: np.ndarray  # (K, N+1) m/s
    a: np.ndarray  # (K, N+1) m/s^2
    u: np.ndarray  # (K, N+1) m/s^2, command issued at the tick
    s: np.ndarray  # (K, N+1) m, spacing to the predecessor; column 0 is NaN
    limited_ticks: tuple[int, ...]  # per follower, ticks where the envelope bound

    @property
    def ids(self) -> list[int]:
        return list(range(self.v.shape[1]))


LAWS = {"predictor": Law.PREDICTOR, "nominal": Law.NOMINAL}


def initial_positions(sc: Scenario) -> np.ndarray:
    x = [0.0]
    lengths = [sc.leader.length] + [f.config.length for f in sc.followers]
    for n, f in enumerate(sc.followers):
        x.append(x[-1] - lengths[n] - f.spacing)
    return np.array(x)


def driver_ticks(sc: Scenario) -> tuple[int, int | None]:
    """The ticks at which every follower's daemon engages, and goes OFF for the driver's
    brake, on the bench: at the first HMI frame that shows the scripted action."""
    every = max(1, round(Codec().cycle_time("DRIVER_HMI") / sc.ts))
    brake = sc.seen_tick(sc.brake_tick, every) if sc.brake_tick is not None else None
    return sc.seen_tick(sc.engage_tick, every), brake


@dataclass
class _Platoon:
    """What one run drives: the followers' controllers and memories, the vehicles as they are
    (a scenario's ``plant:``, which the controllers may not know), and their input delays."""

    ctrls: list[Controller]
    states: list[ControllerState]
    comm: list[int]  # ticks, each follower's V2V delay
    plant: Platoon
    delays: list[DelayLine]
    gains: list[float]
    lengths: np.ndarray
    v0: list[float]


def _platoon(sc: Scenario, limited: bool) -> _Platoon:
    cfgs = [f.config for f in sc.followers]
    ctrls = [build_controller(c, limited=limited) for c in cfgs]
    acts = [f.plant for f in sc.followers]
    lengths = np.array([sc.leader.length] + [c.length for c in cfgs])
    plant = Platoon([sc.leader.tau] + [p.tau for p in acts], sc.plant_step, sc.steps_per_tick)
    v0 = np.array([sc.leader.speed] + [f.speed for f in sc.followers])
    plant.set_state(initial_positions(sc), v0, np.zeros(len(v0)))
    return _Platoon(
        ctrls=ctrls, states=[initial_state(c) for c in ctrls],
        comm=[c.comm_delay_ticks for c in cfgs], plant=plant,
        delays=[DelayLine(sc.leader.delay_ticks)] + [DelayLine(p.delay_ticks) for p in acts],
        gains=[1.0] + [p.gain for p in acts], lengths=lengths, v0=v0.tolist())


def _noise_draws(sc: Scenario, followers: int) -> np.ndarray | None:
    """Six standard normal draws per follower per tick (spacing, speed, the predecessor's v,
    own a, the predecessor's a and u), in one call: the same stream as drawn one by one."""
    if not sc.noise.enabled:
        return None
    return np.random.default_rng(sc.noise.seed).standard_normal((sc.ticks, followers, 6))


def simulate(sc: Scenario, controller: str = "predictor", limited: bool = True,
             engage_ticks: Sequence[int] | None = None) -> SimResult:
    """The platoon as the bench runs it: each follower is driven (zero command) until its
    daemon engages at the driver's press, starts bumplessly from its measured acceleration,
    and before t = 0 has received its predecessor's V2V frames at standstill input (u = 0).

    ``engage_ticks``: the tick at which each follower engaged, where a bench run says so
    (its daemon saw the engage frame a tick later than ``driver_ticks`` expects when the
    frame reached the bus after that tick); by default every follower at ``driver_ticks``."""
    pl = _platoon(sc, limited)
    engage_k, brake_k = driver_ticks(sc)
    engaged = list(engage_ticks) if engage_ticks is not None else [engage_k] * len(sc.followers)
    if len(engaged) != len(sc.followers):
        raise ValueError(f"{len(engaged)} engage ticks for {len(sc.followers)} followers")
    samples, u = _drive(sc, pl, LAWS[controller], engaged, brake_k)
    x, v, a = (np.ascontiguousarray(samples[:, :, c]) for c in range(3))
    s = np.full(x.shape, np.nan)
    s[:, 1:] = x[:, :-1] - x[:, 1:] - pl.lengths[:-1]
    return SimResult(sc, controller, np.arange(sc.ticks) * sc.ts, x, v, a, u, s,
                     tuple(st.limited_ticks for st in pl.states))


def _drive(sc: Scenario, pl: _Platoon, law: Law, engaged: list[int],
           brake_k: int | None) -> tuple[np.ndarray, np.ndarray]:
    """Every tick: sample, each follower's step, the delayed commands, the plant. Returns the
    [x, v, a] samples (K, N+1, 3) and the commands (K, N+1). The per-vehicle arithmetic runs
    on Python floats, several times faster than on numpy scalars."""
    n, noise = len(pl.v0), sc.noise
    draws = _noise_draws(sc, n - 1)
    samples = np.empty((sc.ticks, n, 3))
    # per tick, lists of floats
    v_rows: list[list[float]] = []
    a_rows: list[list[float]] = []
    sent_rows: list[list[float]] = []
    u_rows: list[list[float]] = []
    lengths, leader = pl.lengths.tolist(), sc.leader.commands.tolist()
    for k in range(sc.ticks):
        samples[k] = pl.plant.state
        xk, vk, ak = pl.plant.state.T.tolist()
        uk, sent = [0.0] * n, [0.0] * n
        uk[0] = sent[0] = leader[k]
        v_rows.append(vk)
        a_rows.append(ak)
        sent_rows.append(sent)
        u_rows.append(uk)
        braking = brake_k is not None and k >= brake_k
        e_k = draws[k].tolist() if draws is not None else None
        for i, ctrl, st, comm, engage_k in zip(range(1, n), pl.ctrls, pl.states, pl.comm,
                                               engaged, strict=True):
            j = k - comm
            if j >= 0:
                pv, pa, pu = v_rows[j][i - 1], a_rows[j][i - 1], sent_rows[j][i - 1]
            else:  # the frames of the vehicles standing by before t = 0
                pv, pa, pu = pl.v0[i - 1], 0.0, 0.0
            s_i, v_i, a_i = xk[i - 1] - xk[i] - lengths[i - 1], vk[i], ak[i]
            if e_k is not None:
                e = e_k[i - 1]
                s_i, v_i, a_i = (s_i + noise.spacing * e[0], v_i + noise.speed * e[1],
                                 a_i + noise.accel * e[3])
                pv, pa, pu = pv + noise.v2v * e[2], pa + noise.v2v * e[4], pu + noise.v2v * e[5]
            st.pred.place(j, pu)
            if braking or k < engage_k:  # the driver drives: the brake, or no command
                uk[i] = DRIVER_BRAKE if braking else 0.0
                sent[i] = a_i
                continue
            if k == engage_k:
                engage(st, a_i, ctrl.envelope)
            _, uk[i] = control_step(ctrl, st, StepInputs(s_i, v_i, pv, a_i, pa, j, law))
            sent[i] = uk[i]
        applied = [g * d.push(c) for g, d, c in zip(pl.gains, pl.delays, uk, strict=True)]
        pl.plant.advance_end(applied, sc.steps_per_tick)
    return samples, np.array(u_rows)
