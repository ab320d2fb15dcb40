"""What a platoon's buses say, vehicle by vehicle: the model of ``cacc monitor``.

Each vehicle is one channel of our contract (its daemon's setpoints, V2V_OUT and status
frames, and the sensor, V2V and driver frames it reads). ``PlatoonView.on_frame`` takes
every frame with its channel and time and keeps, per vehicle, what an engineer at the
bench or the vehicle PC asks first: the mode and since when, the fault bits the daemon's
status gave when the mode changed, the radar's spacing and relative speed, the vehicle's
own speed and acceleration (its V2V_OUT broadcast), the setpoint, when V2V last arrived,
the daemon's tick figures, and per message how many frames came, how many failed their
check, repeated their alive counter or skipped some. Mode changes are kept in order, and a
window of each vehicle's acceleration gives the platoon's string-stability ratios as the
bench's report computes them (||a_i|| / ||a_{i-1}||).

Pure: frames and their times in, the view out; no bus, clock or terminal. The monitor's
shells (live on a bus, or replaying a recording) feed it.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from dataclasses import dataclass, field
from enum import StrEnum

from .contract import (
    AccelSetpoint,
    CaccStatus,
    Codec,
    RadarTarget,
    TickStats,
    V2vState,
    check_counter,
)
from .errors import FrameError
from .modes import Mode

WINDOW = 10.0  # s of acceleration kept per vehicle for the string-stability ratio
COUNTER_TIMEOUT = 0.5  # s: after this long without a frame its next counter is taken as it is
# m/s^2 RMS over the window below which the vehicle ahead is taken as steady: a ratio of
# two vehicles' sensor noise says nothing of string stability
STEADY_RMS = 0.02


class Cause(StrEnum):
    """A fault bit of CACC_STATUS: what the daemon said was wrong when its mode changed."""

    RADAR = "RADAR"
    WHEEL_SPEED = "WHEEL_SPEED"
    IMU = "IMU"
    V2V_STALE = "V2V_STALE"
    V2V_IMPLAUSIBLE = "V2V_IMPLAUSIBLE"
    HMI = "HMI"
    DEADLINE = "DEADLINE"
    SEND = "SEND"
    INTERNAL = "INTERNAL"
    TAKEOVER = "TAKEOVER"  # a takeover request, with or without a fault


FAULT_BITS = {Cause.RADAR: "fault_radar", Cause.WHEEL_SPEED: "fault_wheel_speed",
              Cause.IMU: "fault_imu", Cause.V2V_STALE: "fault_v2v_stale",
              Cause.V2V_IMPLAUSIBLE: "fault_v2v_implausible", Cause.HMI: "fault_hmi",
              Cause.DEADLINE: "fault_deadline", Cause.SEND: "fault_send",
              Cause.INTERNAL: "fault_internal", Cause.TAKEOVER: "takeover_request"}


@dataclass
class FrameCounts:
    """One message on one channel: frames seen and what was wrong with them."""

    frames: int = 0
    bad: dict[str, int] = field(default_factory=dict)  # by FrameError reason: crc, length, ...
    repeated: int = 0  # the newest's alive counter again
    reordered: int = 0  # a counter behind the newest: an older frame delivered late
    lost: int = 0  # counters skipped
    counter: int | None = None
    last: float = -math.inf


@dataclass(frozen=True)
class ModeChange:
    t: float
    vehicle: str
    old: Mode | None
    new: Mode
    causes: tuple[Cause, ...]


@dataclass
class VehicleView:
    name: str
    mode: Mode | None = None
    mode_since: float | None = None
    causes: tuple[Cause, ...] = ()
    radar: RadarTarget | None = None
    own: V2vState | None = None  # its V2V_OUT: speed, acceleration, input
    setpoint: AccelSetpoint | None = None
    v2v_at: float | None = None  # when V2V_IN last arrived
    status: CaccStatus | None = None
    tick: TickStats | None = None
    counts: dict[str, FrameCounts] = field(default_factory=dict)
    accel: deque[tuple[float, float]] = field(default_factory=deque)  # (t, a) over WINDOW
    spacing: deque[tuple[float, float]] = field(default_factory=deque)  # (t, s) over WINDOW

    def time_gap(self) -> float | None:
        """s: spacing over own speed, while it moves."""
        if self.radar is None or not self.radar.target_valid or self.own is None \
                or self.own.speed < 0.5:
            return None
        return self.radar.spacing / self.own.speed

    def v2v_age(self, now: float) -> float | None:
        return None if self.v2v_at is None else now - self.v2v_at


@dataclass
class PlatoonView:
    """The platoon, vehicle 1 first: one contract channel each."""

    channels: list[str]
    codec: Codec = field(default_factory=Codec)
    window: float = WINDOW
    vehicles: dict[str, VehicleView] = field(init=False)
    changes: list[ModeChange] = field(default_factory=list)
    unknown: int = 0  # frames on no channel of the platoon, or of no message of ours
    now: float = -math.inf

    def __post_init__(self) -> None:
        self.vehicles = {c: VehicleView(c) for c in self.channels}

    def on_frame(self, channel: str, t: float, frame_id: int, data: bytes) -> None:
        self.now = max(self.now, t)
        v = self.vehicles.get(channel)
        name = self.codec.name_of(frame_id)
        if v is None or name is None:
            self.unknown += 1
            return
        counts = v.counts.setdefault(name, FrameCounts())
        counts.frames += 1
        try:
            rec = self.codec.decode(frame_id, data)
        except FrameError as err:
            counts.bad[err.reason] = counts.bad.get(err.reason, 0) + 1
            return
        if rec.counter is not None and not _in_sequence(counts, rec.counter, t,
                                                        self.codec.counter_modulo):
            return
        counts.last = t
        self._take(v, name, rec.value, t)

    def _take(self, v: VehicleView, name: str, value: object, t: float) -> None:
        if isinstance(value, CaccStatus):
            self._status(v, value, t)
        elif isinstance(value, RadarTarget):
            v.radar = value
            if value.target_valid:
                _keep(v.spacing, (t, value.spacing), self.window)
        elif isinstance(value, AccelSetpoint):
            v.setpoint = value
        elif isinstance(value, TickStats):
            v.tick = value
        elif isinstance(value, V2vState) and name == "V2V_IN":
            v.v2v_at = t
        elif isinstance(value, V2vState):
            v.own = value
            _keep(v.accel, (t, value.accel), self.window)

    def _status(self, v: VehicleView, st: CaccStatus, t: float) -> None:
        v.status = st
        mode = Mode(st.mode)
        if mode is v.mode:
            return
        causes = tuple(c for c, bit in FAULT_BITS.items() if getattr(st, bit))
        self.changes.append(ModeChange(t, v.name, v.mode, mode, causes))
        v.mode, v.mode_since, v.causes = mode, t, causes

    def string_ratios(self) -> list[float | None]:
        """||a_i|| / ||a_{i-1}|| over the window for vehicles 2.., as the report's ratios;
        None while either has too few samples or the one ahead is steady (STEADY_RMS)."""
        accels = [self.vehicles[c].accel for c in self.channels]
        return [None if len(ahead) < 2 or len(here) < 2 or _rms(ahead) < STEADY_RMS
                else _norm(here) / _norm(ahead) for ahead, here in itertools.pairwise(accels)]


def _in_sequence(counts: FrameCounts, counter: int, t: float, modulo: int) -> bool:
    """Whether a frame's alive counter is new data; counts the repeated and the skipped."""
    if counts.counter is not None:
        seq = check_counter(counter, counts.counter, modulo, t - counts.last <= COUNTER_TIMEOUT)
        if seq.stale == "repeated":
            counts.repeated += 1
        elif seq.stale == "reordered":
            counts.reordered += 1
        if seq.stale is not None:
            return False
        counts.lost += seq.lost
    counts.counter = counter
    return True


def _keep(samples: deque[tuple[float, float]], sample: tuple[float, float],
          window: float) -> None:
    samples.append(sample)
    while samples and samples[0][0] < sample[0] - window:
        samples.popleft()


def _norm(samples: deque[tuple[float, float]]) -> float:
    return math.sqrt(sum(a * a for _t, a in samples))


def _rms(samples: deque[tuple[float, float]]) -> float:
    return _norm(samples) / math.sqrt(len(samples))
