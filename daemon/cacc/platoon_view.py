"""What a platoon's buses say, vehicle by vehicle: the model of ``cacc monitor``.

Each vehicle is one channel of our contract (its daemon's setpoints, V2V_OUT and status
frames, and the sensor, V2V and driver frames it reads), or, when its config names a vehicle
profile, the profile's channels: the car's own frames decoded and checked through the
profile (its DBCs, counters and checksums), our contract's where the profile puts them.
``PlatoonView.on_frame`` takes every frame with its channel and time and keeps, per
vehicle, what an engineer at the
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

import functools
import itertools
import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

from .config import ControlGains, VehicleConfig
from .contract import (
    AccelSetpoint,
    CaccStatus,
    Codec,
    ImuAccel,
    ModeChangeFrame,
    RadarTarget,
    TickStats,
    V2vState,
    check_counter,
)
from .errors import FrameError
from .modes import Code, Mode
from .profile import DEFAULT_PROFILE, Profile
from .profile_load import load_profile
from .radar_list import ListRadar
from .radar_slots import SlotRadar, radar_reader
from .vehicle_codec import VehicleCodec

WINDOW = 10.0  # s of acceleration kept per vehicle for the string-stability ratio
COUNTER_TIMEOUT = 0.5  # s: after this long without a frame its next counter is taken as it is
# m/s^2 RMS over the window below which the vehicle ahead is taken as steady: a ratio of
# two vehicles' sensor noise says nothing of string stability
STEADY_RMS = 0.02

SAMPLE = 0.05  # s between the windows' samples: 5 contract cycles, 200 over WINDOW
SAMPLE_SLACK = 0.001  # s: a frame a little early still takes its sample

Take = Callable[[float], None]  # a good frame, kept as its message's newest: its time
Check = Callable[[bytes], "int | None"]  # a frame's check: its counter, FrameError if bad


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


# a message on a channel: its counts, where its newest frame is kept, its name, what else
# a good frame of it does, its check and its alive counter's cycle
Route = tuple[FrameCounts, dict[str, tuple[int, bytes]], str, Take | None, Check, int]


def profile_of(cfg: VehicleConfig) -> Profile:
    return load_profile(cfg.profile or DEFAULT_PROFILE, Path(cfg.source).parent)


def bus_names(cfg: VehicleConfig, primary: str) -> dict[str, str]:
    """Bus name -> the profile's logical channel, for a vehicle whose first channel is on
    bus ``primary``: as its config binds them when ``primary`` is the bus it binds first
    (on the vehicle), else as the bench names them (``primary`` for the first,
    ``primary-LOGICAL`` for the others: vcan1-radar, a bench recording)."""
    logical = list(profile_of(cfg).channels)
    first = cfg.channels.get(logical[0])
    bound = first is not None and first.channel == primary
    out = {primary: logical[0]}
    for name in logical[1:]:
        b = cfg.channels.get(name)
        out[b.channel if bound and b is not None and b.channel else f"{primary}-{name}"] = name
    return out


@dataclass(frozen=True)
class ModeChange:
    t: float
    vehicle: str
    old: Mode | None
    new: Mode
    causes: tuple[Cause, ...]
    code: Code | None = None  # the daemon's reason code (CACC_MODE_CHANGE), when it sent one


@dataclass
class VehicleView:
    """One vehicle as its frames say. The values shown (radar, own, setpoint, tick) are
    decoded from the newest good frame when asked: every frame is checked and counted,
    few are decoded (the status, each mode change's; the samples of the windows)."""

    name: str
    codec: Codec = field(default_factory=Codec, repr=False)
    mode: Mode | None = None
    mode_since: float | None = None
    causes: tuple[Cause, ...] = ()
    code: Code | None = None  # the last change's reason code, from CACC_MODE_CHANGE
    status: CaccStatus | None = None
    v2v_at: float | None = None  # when V2V_IN last arrived
    counts: dict[str, FrameCounts] = field(default_factory=dict)
    accel: deque[tuple[float, float]] = field(default_factory=deque)  # (t, a) over WINDOW
    spacing: deque[tuple[float, float]] = field(default_factory=deque)  # (t, s) over WINDOW
    newest: dict[str, tuple[int, bytes]] = field(default_factory=dict)  # ID, payload
    # its config's (CACC, ACC fallback) gains, when the monitor was given it: the spacing
    # the daemon aims at, r_i + h_i v_i, with the fallback's headway in ACC_FALLBACK
    gains: tuple[ControlGains, ControlGains] | None = None
    error: deque[tuple[float, float]] = field(default_factory=deque)  # (t, s - s_des)
    changes_seen: int | None = None  # the last CACC_MODE_CHANGE's ChangeCount
    pending: tuple[Mode, Code | None] | None = None  # a change announced, its status to come
    # the car's own frames through its profile: the profile's codec, and bus -> logical
    vehicle: VehicleCodec | None = field(default=None, repr=False)
    buses: dict[str, str] = field(default_factory=dict)
    _decoded: dict[str, tuple[Any, Any]] = field(default_factory=dict, repr=False)

    # an object radar's cycles, as the daemon assembles them, and their newest target
    objects: ListRadar | SlotRadar | None = field(default=None, repr=False)
    object_target: RadarTarget | None = None

    @property
    def radar(self) -> RadarTarget | None:
        vc = self.vehicle
        if self.objects is not None:
            return self.object_target
        if vc is not None and "radar" in vc.inputs:
            return self._mapped_input("radar")
        return self.value("RADAR_TARGET")

    @property
    def imu(self) -> ImuAccel | None:
        """The IMU's newest: the car's own frame where the profile maps it."""
        vc = self.vehicle
        if vc is not None and "accel" in vc.inputs:
            return self._mapped_input("accel")
        return self.value("IMU_ACCEL")

    @property
    def own(self) -> V2vState | None:
        """Its V2V_OUT: speed, acceleration, input."""
        return self.value("V2V_OUT")

    @property
    def setpoint(self) -> AccelSetpoint | None:
        vc = self.vehicle
        if vc is not None and vc.setpoint is not None:
            return self._mapped_setpoint()
        return self.value("ACC_SETPOINT")

    def mapped(self, name: str) -> dict[str, float] | None:
        """The newest good frame of the car's message ``name``, its mapped signals in SI
        (by the profile's keys), or None."""
        got, vc = self.newest.get(name), self.vehicle
        if got is None or vc is None:
            return None
        cached = self._decoded.get(name)
        if cached is not None and cached[0] is got[1]:
            return dict(cached[1])
        channel = next(ch for (ch, msg) in vc.codecs if msg == name)
        values = vc.decode(channel, *got).values
        self._decoded[name] = (got[1], values)
        return dict(values)

    def own_roles(self) -> list[tuple[str, str]]:
        """(role, message) of each car's message its profile maps, inputs then the
        setpoint's."""
        vc = self.vehicle
        if vc is None:
            return []
        out = [("input", msg) for m in vc.inputs.values() for _ch, msg in m.messages]
        if vc.setpoint is not None:
            out.append(("output", vc.setpoint.accel.message.name))
        return list(dict.fromkeys(out))

    def own_signals(self, name: str) -> dict[str, float] | None:
        """The newest good frame of the car's message ``name``: each signal the profile
        maps, in its DBC's unit."""
        got, vc = self.newest.get(name), self.vehicle
        if got is None or vc is None:
            return None
        codec = next(c for (_ch, msg), c in vc.codecs.items() if msg == name)
        names = mapped_names(vc, name)
        values, _counter = codec.decode(got[1], names)
        return dict(zip(names, values, strict=True))

    def _mapped_input(self, key: str) -> Any:
        """Input ``key`` built from the newest frames of the messages it spans."""
        vc = self.vehicle
        assert vc is not None
        values: dict[str, float] = {}
        for _ch, msg in vc.inputs[key].messages:
            part = self.mapped(msg)
            if part is None:
                return None
            values.update(part)
        return vc.build(key, values)

    def _mapped_setpoint(self) -> AccelSetpoint | None:
        vc = self.vehicle
        assert vc is not None and vc.setpoint is not None
        got = self.newest.get(vc.setpoint.accel.message.name)
        if got is None:
            return None
        command, bits, _counter = vc.decode_setpoint(got[1])
        return AccelSetpoint(int(bits.get("mode", self.mode or 0)),
                             bits.get("engaged", 0.0) >= 0.5, bits.get("takeover", 0.0) >= 0.5,
                             command)

    @property
    def tick(self) -> TickStats | None:
        return self.value("CACC_TICK_STATS")

    def value(self, name: str) -> Any:
        """The newest good frame of message ``name``, decoded (once), or None."""
        got = self.newest.get(name)
        if got is None:
            return None
        cached = self._decoded.get(name)
        if cached is not None and cached[0] is got[1]:
            return cached[1]
        value = self.codec.decode(*got).value
        self._decoded[name] = (got[1], value)
        return value

    def time_gap(self) -> float | None:
        """s: spacing over own speed, while it moves."""
        if self.radar is None or not self.radar.target_valid or self.own is None \
                or self.own.speed < 0.5:
            return None
        return self.radar.spacing / self.own.speed

    def desired_spacing(self) -> float | None:
        """m: r_i + h_i v_i, as the daemon's law aims at in its mode (given its config)."""
        own = self.own
        if self.gains is None or own is None:
            return None
        g = self.gains[1] if self.mode is Mode.ACC_FALLBACK else self.gains[0]
        return g.standstill + g.headway * own.speed

    def spacing_error(self) -> float | None:
        radar, desired = self.radar, self.desired_spacing()
        if radar is None or not radar.target_valid or desired is None:
            return None
        return radar.spacing - desired

    def v2v_age(self, now: float) -> float | None:
        return None if self.v2v_at is None else now - self.v2v_at


@dataclass
class PlatoonView:
    """The platoon, vehicle 1 first: one contract channel each."""

    channels: list[str]
    codec: Codec = field(default_factory=Codec)
    window: float = WINDOW
    configs: list[VehicleConfig] | None = None  # one per channel: the desired spacing
    vehicles: dict[str, VehicleView] = field(init=False)
    changes: list[ModeChange] = field(default_factory=list)
    unknown: int = 0  # frames on no channel of the platoon, or of no message of ours
    now: float = -math.inf

    def __post_init__(self) -> None:
        self.vehicles = {c: VehicleView(c, self.codec) for c in self.channels}
        self._bus: dict[str, VehicleView] = dict(self.vehicles)  # every bus -> its vehicle
        for c, cfg in zip(self.channels, self.configs or [], strict=False):
            v = self.vehicles[c]
            v.gains = (cfg.gains, cfg.fallback)
            profile = profile_of(cfg)
            if profile.used:  # the car's own frames: decoded through its profile
                v.vehicle = VehicleCodec(profile, cfg.wheel_radius)
                v.buses = bus_names(cfg, c)
                radar = v.vehicle.objects
                if radar is not None:
                    head = profile.used[(radar.channel, radar.messages[0].name)]
                    assert head.timeout is not None
                    v.objects = radar_reader(radar, head.timeout)
                self._bus.update(dict.fromkeys(v.buses, v))
        # (channel, frame ID) -> its counts and what takes it: one lookup per frame
        self._routes: dict[tuple[str, int], Route] = {}

    @property
    def buses(self) -> list[str]:
        """Every bus the platoon's frames come on: each vehicle's, its profile's all."""
        return list(self._bus)

    def on_frame(self, channel: str, t: float, frame_id: int, data: bytes) -> None:
        if t > self.now:
            self.now = t
        route = self._routes.get((channel, frame_id)) or self._route(channel, frame_id)
        if route is None:
            self.unknown += 1
            return
        counts, newest, name, take, check, modulo = route
        counts.frames += 1
        try:
            counter = check(data)
        except FrameError as err:
            counts.bad[err.reason] = counts.bad.get(err.reason, 0) + 1
            return
        if counter is not None and not _in_sequence(counts, counter, t, modulo):
            return
        counts.last = t
        newest[name] = (frame_id, data)
        if take is not None:
            take(t)

    def _route(self, channel: str, frame_id: int) -> Route | None:
        """The first frame of a message on a channel: where its frames go from now on."""
        v = self._bus.get(channel)
        if v is None:
            return None
        own = _own_message(v, channel, frame_id)
        if own is not None:
            name, check, modulo = own
            route: Route = (v.counts.setdefault(name, FrameCounts()), v.newest, name,
                            self._own_taker(v, name), check, modulo)
        else:
            ours = self.codec.name_of(frame_id)
            if ours is None:
                return None
            route = (v.counts.setdefault(ours, FrameCounts()), v.newest, ours,
                     self._taker(v, ours), functools.partial(self.codec.check, frame_id),
                     self.codec.counter_modulo)
        self._routes[(channel, frame_id)] = route
        return route

    def _own_taker(self, v: VehicleView, name: str) -> Take | None:
        """A car's radar message samples the spacing windows, as RADAR_TARGET does; an
        object radar's frames are assembled first, a complete cycle giving the target."""
        if v.objects is not None and name in {c.name for c in v.objects.codec.messages}:
            return self._object_taker(v, name, v.objects)
        vc = v.vehicle
        if vc is None or "radar" not in vc.inputs or \
                name not in {msg for _ch, msg in vc.inputs["radar"].messages}:
            return None
        return self._taker(v, "RADAR_TARGET")

    def _object_taker(self, v: VehicleView, name: str, radar: ListRadar | SlotRadar) -> Take:
        sample = self._taker(v, "RADAR_TARGET")
        assert sample is not None

        def take(t: float) -> None:
            fid, data = v.newest[name]
            own, imu = v.own, v.imu
            target, why = radar.on_frame(fid, data, t, own.speed if own is not None else 0.0,
                                         imu.yaw_rate if imu is not None else 0.0)
            if why is not None:  # a cycle fault: counted against its message
                bad = v.counts[name].bad
                bad[why] = bad.get(why, 0) + 1
            elif target is not None:
                v.object_target = target
                sample(t)

        return take

    def _taker(self, v: VehicleView, name: str) -> Take | None:
        """What a good frame of ``name`` does to ``v`` beyond being kept as the newest: the
        status is decoded (a mode change is in it), and so is the daemon's mode change; the
        radar's and V2V_OUT's every SAMPLE seconds, into the windows. None: nothing more."""
        window = self.window
        due = [-math.inf]  # the next sample's time

        def sample_due(t: float) -> bool:
            if t < due[0]:
                return False
            due[0] = t + SAMPLE - SAMPLE_SLACK
            return True

        def radar(t: float) -> None:
            if sample_due(t) and (r := v.radar) is not None and r.target_valid:
                _keep(v.spacing, (t, r.spacing), window)
                if (e := v.spacing_error()) is not None:
                    _keep(v.error, (t, e), window)  # beside it, given the config

        def own(t: float) -> None:
            if sample_due(t) and (o := v.own) is not None:
                _keep(v.accel, (t, o.accel), window)

        def v2v_in(t: float) -> None:
            v.v2v_at = t

        takers: dict[str, Take] = {
            "CACC_STATUS": lambda t: self._status(v, v.value(name), t),
            "CACC_MODE_CHANGE": lambda _t: self._mode_change(v, v.value(name)),
            "RADAR_TARGET": radar, "V2V_OUT": own, "V2V_IN": v2v_in}
        return takers.get(name)

    def _status(self, v: VehicleView, st: CaccStatus, t: float) -> None:
        v.status = st
        mode = Mode(st.mode)
        if mode is v.mode:
            return
        causes = tuple(c for c, bit in FAULT_BITS.items() if getattr(st, bit))
        code = v.pending[1] if v.pending is not None and v.pending[0] is mode else None
        self.changes.append(ModeChange(t, v.name, v.mode, mode, causes, code))
        v.mode, v.mode_since, v.causes, v.code, v.pending = mode, t, causes, code, None

    def _mode_change(self, v: VehicleView, frame: ModeChangeFrame) -> None:
        """The daemon announces a change (before the status that shows it) or repeats its
        last; a repeat of a change already seen says nothing new."""
        if frame.change_count == v.changes_seen:
            return
        v.changes_seen = frame.change_count
        mode, code = Mode(frame.mode), self.codec.code_of(frame.code)
        if mode is v.mode:  # its status came first, or the monitor joined after the change
            v.code = code
            return
        v.pending = (mode, code)

    def string_ratios(self) -> list[float | None]:
        """||a_i|| / ||a_{i-1}|| over the window for vehicles 2.., as the report's ratios;
        None while either has too few samples or the one ahead is steady (STEADY_RMS)."""
        accels = [self.vehicles[c].accel for c in self.channels]
        return [None if len(ahead) < 2 or len(here) < 2 or _rms(ahead) < STEADY_RMS
                else _norm(here) / _norm(ahead) for ahead, here in itertools.pairwise(accels)]


def mapped_names(vc: VehicleCodec, message: str) -> tuple[str, ...]:
    """The signals of the car's message ``message`` its profile maps: an input's, or the
    setpoint's (the acceleration and the bits it sets), sorted."""
    names = {r.signal.name for r in vc.profile.refs() if r.message.name == message}
    if vc.setpoint is not None and vc.setpoint.accel.message.name == message:
        names |= {sig.name for sig, _w in vc.setpoint.bits}
    return tuple(sorted(names))


def _own_message(v: VehicleView, bus: str, frame_id: int) -> tuple[str, Check, int] | None:
    """A car's own message the vehicle's profile maps on ``bus``: its name, its check
    (length, counter, checksum and each mapped signal's range) and its counter's cycle."""
    vc, logical = v.vehicle, v.buses.get(bus)
    if vc is None or logical is None:
        return None
    codec = next((c for (ch, _m), c in vc.codecs.items()
                  if ch == logical and c.frame_id == frame_id), None)
    if codec is None:
        return None
    names = mapped_names(vc, codec.name)

    def check(data: bytes) -> int | None:
        return codec.decode(data, names)[1]

    return codec.name, check, codec.integrity.modulo


def _in_sequence(counts: FrameCounts, counter: int, t: float, modulo: int) -> bool:
    """Whether a frame's alive counter is new data; counts the repeated and the skipped."""
    newest = counts.counter
    if newest is not None and (counter - newest) % modulo == 1:
        counts.counter = counter  # the next one: check_counter's answer, sooner
        return True
    if newest is not None:
        seq = check_counter(counter, newest, modulo, t - counts.last <= COUNTER_TIMEOUT)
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
