"""The parts of the emulated world that are not its step: the publication grid, what the
world emulates for each follower, what it tells its shell, and the sensors' error model."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

from cacc.contract import Codec
from cacc_hil.world.dbw import DriveByWire
from cacc_hil.world.radio import V2vRadio

LEAD = 0.002  # s (scenario time) a slot's frames go out before the tick they are for
FIRST_SLOTS = 10  # slots between the world's first wake-up and its first publication
SENSOR_FRAMES = ("RADAR_TARGET", "WHEEL_SPEED", "IMU_ACCEL", "DRIVER_HMI")
TRAJECTORIES = ("x", "v", "a", "u")  # per tick and vehicle: position, speed, accel, command


def _ms(seconds: float) -> int:
    return round(seconds * 1000)


@dataclass(frozen=True)
class Grid:
    """Publication slots: every ``slot`` seconds of the (scaled) monotonic clock."""

    slot: float  # s, the largest period that divides Ts and every published frame's cycle
    every: dict[str, int]  # frame -> slots between two of its frames
    tick: int  # slots per tick Ts
    sync: int  # slots in which every frame's phase repeats: the scenario starts on one

    @classmethod
    def of(cls, codec: Codec, ts: float) -> Grid:
        cycles = {n: _ms(codec.cycle_time(n)) for n in SENSOR_FRAMES}
        slot = math.gcd(_ms(ts), *cycles.values())
        every = {n: c // slot for n, c in cycles.items()}
        tick = _ms(ts) // slot
        return cls(slot / 1000, every, tick, math.lcm(tick, *every.values()))


@dataclass(eq=False)
class FollowerEcus:
    """The ECUs the world emulates for one follower, and what it saw of its daemon."""

    dbw: DriveByWire
    radio: V2vRadio  # carries the predecessor's V2V to this follower
    radius: float  # m, wheel radius
    command: float = 0.0  # the drive-by-wire's output as last given to the plant
    acted: float = -math.inf  # clock time up to which the drive-by-wire has run
    mode: int | None = None  # as the daemon's CACC_STATUS says
    v2v_ok: bool = False
    counters: dict[str, int] = field(default_factory=dict)  # frame -> next alive counter
    received: int = 0
    bad: int = 0  # frames that failed to decode


class Happened(StrEnum):
    """What the world tells its shell, as a code: the shell reports it."""

    STARTED = "started"  # the scenario clock started (t = 0 at ``World.t_start``)
    SECOND = "progress"  # a whole scenario second was reached
    COMPLETE = "complete"  # past the last tick's instant
    NOT_READY = "not_ready"  # the daemons were not all in STANDBY with V2V in time


@dataclass(frozen=True)
class Happening:
    what: Happened
    second: int = 0  # SECOND: which one
    waiting: tuple[int, ...] = ()  # NOT_READY: the vehicles not ready


@dataclass(frozen=True)
class Published:
    """A wake-up that published slots: the oldest one's publication time, and how many
    slots before the one published now were skipped (the shell's lateness figures)."""

    due: float
    skipped: int
