"""Offline platoon simulator: no bus, deterministic, the daemon's own control step.

Vehicle 0 leads with the scenario's command profile; each follower runs ``control_step`` at Ts
on sampled measurements (ZOH), its command passes through an exact delay of D_i, the plant is
integrated exactly at the plant step, and the predecessor's v, a and u reach the follower after
its communication delay D_c. Before t = 0 every command is zero (the paper's u_i(s) = 0), and
the driver's engage and brake act at the ticks the bench's daemons see them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .contract import Codec
from .control import Law, StepInputs, build_controller, control_step, engage, initial_state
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


def simulate(sc: Scenario, controller: str = "predictor", limited: bool = True) -> SimResult:
    """The platoon as the bench runs it: each follower is driven (zero command) until its
    daemon engages at the driver's press, starts bumplessly from its measured acceleration,
    and before t = 0 has received its predecessor's V2V frames at standstill input (u = 0)."""
    law = LAWS[controller]
    n = len(sc.followers) + 1
    ticks, m = sc.ticks, sc.steps_per_tick
    cfgs = [f.config for f in sc.followers]
    ctrls = [build_controller(c, limited=limited) for c in cfgs]
    states = [initial_state(c) for c in ctrls]
    lengths = np.array([sc.leader.length] + [c.length for c in cfgs])
    comm = [c.comm_delay_ticks for c in cfgs]
    # the vehicles as they are (a scenario's plant:), which their controllers may not know
    acts = [f.plant for f in sc.followers]
    delays = [DelayLine(sc.leader.delay_ticks)] + [DelayLine(p.delay_ticks) for p in acts]
    gains = np.array([1.0] + [p.gain for p in acts])
    plant = Platoon([sc.leader.tau] + [p.tau for p in acts], sc.plant_step, m)
    v0 = np.array([sc.leader.speed] + [f.speed for f in sc.followers])
    plant.set_state(initial_positions(sc), v0, np.zeros(n))
    rng = np.random.default_rng(sc.noise.seed)
    noise = sc.noise
    noisy = noise.enabled
    engage_k, brake_k = driver_ticks(sc)

    x = np.empty((ticks, n))
    v = np.empty((ticks, n))
    a = np.empty((ticks, n))
    u = np.zeros((ticks, n))
    s = np.full((ticks, n), np.nan)
    applied = np.empty(n)
    # the ticks' samples as Python floats too: the per-vehicle arithmetic below runs on
    # floats, several times faster than on numpy scalars
    v_rows: list[list[float]] = []
    a_rows: list[list[float]] = []
    sent_rows: list[list[float]] = []
    v0_list = v0.tolist()
    for k in range(ticks):
        st = plant.state
        x[k], v[k], a[k] = st[:, 0], st[:, 1], st[:, 2]
        s[k, 1:] = x[k, :-1] - x[k, 1:] - lengths[:-1]
        vk, ak, sk = v[k].tolist(), a[k].tolist(), s[k].tolist()
        uk = [0.0] * n
        sent = [0.0] * n
        uk[0] = sent[0] = float(sc.leader.commands[k])
        v_rows.append(vk)
        a_rows.append(ak)
        sent_rows.append(sent)
        braking = brake_k is not None and k >= brake_k
        for i in range(1, n):
            j = k - comm[i - 1]
            if j >= 0:
                pv, pa, pu = v_rows[j][i - 1], a_rows[j][i - 1], sent_rows[j][i - 1]
            else:  # the frames of the vehicles standing by before t = 0
                pv, pa, pu = v0_list[i - 1], 0.0, 0.0
            if noisy:
                e = rng.standard_normal(6).tolist()
                meas = (sk[i] + noise.spacing * e[0], vk[i] + noise.speed * e[1],
                        pv + noise.v2v * e[2], ak[i] + noise.accel * e[3],
                        pa + noise.v2v * e[4])
                pu = pu + noise.v2v * e[5]
            else:
                meas = (sk[i], vk[i], pv, ak[i], pa)
            st_i = states[i - 1]
            st_i.pred.place(j, pu)
            if k < engage_k or braking:  # the driver drives: no command, or the brake
                uk[i] = DRIVER_BRAKE if braking else 0.0
                sent[i] = meas[3]
                continue
            if k == engage_k:
                engage(st_i, meas[3], ctrls[i - 1].envelope)
            _, uk[i] = control_step(ctrls[i - 1], st_i, StepInputs(*meas, j, law))
            sent[i] = uk[i]
        u[k] = uk
        for i in range(n):
            applied[i] = gains[i] * delays[i].push(uk[i])
        plant.advance(applied, m)
    return SimResult(sc, controller, np.arange(ticks) * sc.ts, x, v, a, u, s,
                     tuple(st.limited_ticks for st in states))
