"""The world's parts as a scenario gives them: each follower's ECUs, and the platoon's plant
with the vehicles as they are (a scenario's ``plant:``), which their controllers may not
know."""

from __future__ import annotations

import numpy as np

from cacc.contract import Codec
from cacc.plant import ExactPlatoon
from cacc.scenario import Scenario
from cacc.sim import initial_positions
from cacc_hil.world.dbw import DriveByWire
from cacc_hil.world.parts import LEAD, FollowerEcus
from cacc_hil.world.radio import V2vRadio
from cacc_hil.world.wiring import Wiring


def follower_ecus(sc: Scenario, codec: Codec, rng: np.random.Generator,
                  wires: list[Wiring]) -> list[FollowerEcus]:
    """Each follower's drive-by-wire (reading the setpoint its profile names) and the radio
    that carries its predecessor's V2V."""
    h = sc.hil
    return [FollowerEcus(DriveByWire(*w.setpoint_reader(codec), h.setpoint_timeout,
                                     h.coast_time, h.fallback_decel),
                         V2vRadio(f.config.comm_delay_ticks * f.config.ts, h.v2v_loss,
                                  h.v2v_jitter, rng), f.config.wheel_radius)
            for f, w in zip(sc.followers, wires, strict=True)]


def platoon_plant(sc: Scenario) -> tuple[ExactPlatoon, list[float], float]:
    """The plant in its initial state, each vehicle's powertrain gain (the leader's 1), and
    the lead with which a slot is published: LEAD, or half the shortest input delay."""
    acts = [f.plant for f in sc.followers]
    gains = [1.0] + [p.gain for p in acts]
    delays = [sc.leader.delay_ticks * sc.ts] + [p.delay_ticks * sc.ts for p in acts]
    lead = min(LEAD, 0.5 * min(delays)) if min(delays) > 0 else 0.0
    plant = ExactPlatoon([sc.leader.tau] + [p.tau for p in acts], delays, sc.plant_step)
    v0 = np.array([sc.leader.speed] + [f.speed for f in sc.followers])
    plant.set_state(initial_positions(sc), v0, np.zeros(len(sc.followers) + 1))
    return plant, gains, lead
