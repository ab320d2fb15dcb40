"""Received inputs: decoding, E2E sequence checks, physical plausibility and freshness.

Every frame is decoded with the DBC. Per input:

* a CRC mismatch, wrong length, invalid counter or out-of-range value drops the frame and
  counts it; ``bad_frames`` of them in a row make the input invalid until a good frame;
* a repeated alive counter is no new data (the input keeps ageing);
* a counter jump counts the frames lost in between; a counter behind the newest (a
  reordered or late frame) is no new data either, and is counted; after a timeout any new
  counter is taken (the sender may have restarted), a repeated one never;
* a radar spacing that jumps by more than ``limits.spacing_jump`` from the previous one
  carried forward at its relative speed, under the same target ID, is implausible (a
  glitch), until the radar has timed out and the new target is taken; under another ID it
  is another vehicle, and the tick sees a target change;
* the input is fresh while its newest good frame is younger than its timeout.

Times here are ``time.monotonic()`` seconds taken at receipt: CAN timestamps are wall-clock.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import can

from cacc.config import VehicleConfig
from cacc.contract import (
    Codec,
    ImuAccel,
    RadarTarget,
    Received,
    V2vState,
    WheelSpeed,
    check_counter,
)
from cacc.control import PredecessorHistory
from cacc.errors import FrameError
from cacc.modes import CHANNEL_CODES, Code, Reason
from cacc.profile import DEFAULT_PROFILE, Contract, ObjectsMap, Profile, SlotsMap
from cacc.profile_load import load_profile
from cacc.radar_list import ListRadar
from cacc.radar_slots import SlotRadar, radar_reader
from cacc.vehicle_codec import VehicleCodec

from .step import Sample

ALIGN_WINDOW = 100  # V2V arrivals over which the smallest lag sets the alignment
ACCEL_PLAUSIBLE = 15.0  # m/s^2, beyond any road vehicle's longitudinal capability
# an object radar's bookkeeping sees no counter: its readers check the cycle and slot
# counters themselves, so this modulo is never used
NO_COUNTER = 1 << 16


@dataclass
class InputChannel:
    """Freshness and sequence bookkeeping of one input."""

    name: str
    timeout: float  # s
    bad_limit: int
    modulo: int  # the alive counter's cycle (the DBC's Counter)
    value: Any = None
    rx_time: float = -math.inf
    counter: int | None = None
    consecutive_bad: int = 0
    counts: dict[str, int] = field(default_factory=dict)

    def _count(self, key: str, n: int = 1) -> None:
        self.counts[key] = self.counts.get(key, 0) + n

    @property
    def valid(self) -> bool:
        return self.value is not None and self.consecutive_bad < self.bad_limit

    def fresh(self, now: float) -> bool:
        return self.valid and now - self.rx_time <= self.timeout

    def age(self, now: float) -> float:
        return now - self.rx_time

    def reject(self, reason: str) -> None:
        self._count(reason)
        self.consecutive_bad += 1

    def accept(self, rec: Received, now: float) -> bool:
        """Take a good frame; False when it carries no new data (repeated or old counter)."""
        self._count("frames")
        self.consecutive_bad = 0
        if rec.counter is not None and self.counter is not None:
            in_sequence = now - self.rx_time <= self.timeout
            seq = check_counter(rec.counter, self.counter, self.modulo, in_sequence)
            if seq.stale:
                self._count(seq.stale)
                return False
            if in_sequence and seq.lost:  # after a timeout the gap is not counted as lost
                self._count("lost", seq.lost)
        self.counter = rec.counter
        self.value = rec.value
        self.rx_time = now
        return True

    def problem(self, now: float, label: str | None = None) -> Reason | None:
        """Why this input is unusable at ``now``, coded as input ``label``'s (default: its
        own name's); the text names both when they differ (a message of a mapped input)."""
        key = label or self.name
        who = self.name if label is None else f"{label} ({self.name})"
        never, invalid, timeout = CHANNEL_CODES[key]
        if self.value is None:
            return Reason(never, f"{who} never received")
        if self.consecutive_bad >= self.bad_limit:
            return Reason(invalid, f"{who} invalid ({self.consecutive_bad} bad frames in a row)")
        if now - self.rx_time > self.timeout:
            return Reason(timeout, f"{who} timeout ({(now - self.rx_time) * 1000:.0f} ms)")
        return None


class MappedInput:
    """An input a vehicle profile maps onto signals of one or more messages (the driver from
    the buttons, the pedals and the ESP): each message keeps its own freshness and sequence
    (``parts``), and the input is as fresh as its stalest part. Reads like an InputChannel."""

    def __init__(self, name: str, codec: VehicleCodec, key: str,
                 parts: list[InputChannel]) -> None:
        self.name = name  # the input's label, CHANNEL_CODES' key
        self.codec = codec
        self.key = key  # the profile's input name: radar, speed, accel, driver
        self.parts = parts
        self._timeout = min(p.timeout for p in parts)
        self.build = codec.inputs[key].build
        self.absolute = codec.inputs[key].absolute  # a radar giving the target's own speed
        # each field's newest SI value, in the profile's field order (None: none yet)
        n = len(codec.inputs[key].fields)
        self.latest: Sequence[float | None] = [None] * n
        self.whole = tuple((i, i) for i in range(n))  # a message's pairs that carry it all
        self.value: Any = None

    @property
    def rx_time(self) -> float:
        parts = self.parts
        return parts[0].rx_time if len(parts) == 1 else min(p.rx_time for p in parts)

    @property
    def timeout(self) -> float:
        return self._timeout

    @property
    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for p in self.parts:
            for k, v in p.counts.items():
                out[k] = out.get(k, 0) + v
        return out

    def candidate(self, pairs: tuple[tuple[int, int], ...], values: tuple[float, ...]
                  ) -> tuple[Any, Sequence[float | None]]:
        """The value this input would have with one message's new ``values`` (``pairs``:
        the message's value index, this input's field index), and the fields it made."""
        if pairs == self.whole:  # one message carries every field, in order: no merge
            return self.build(values), values  # type: ignore[arg-type]
        fields = list(self.latest)
        for src, dst in pairs:
            fields[dst] = values[src]
        if None in fields:
            return None, fields
        return self.build(fields), fields  # type: ignore[arg-type]  # no None left

    def take(self, fields: Sequence[float | None], value: Any) -> None:
        self.latest = fields
        self.value = value

    def fresh(self, now: float) -> bool:
        if self.value is None:
            return False
        return all(p.fresh(now) for p in self.parts)

    def age(self, now: float) -> float:
        return now - self.rx_time

    def problem(self, now: float) -> Reason | None:
        for p in self.parts:
            why = p.problem(now, self.name)
            if why is not None:
                return why
        return None


class V2vAlignment:
    """Maps the sender's tick numbers onto this receiver's ticks.

    The offset is the smallest (receiver tick - sender tick) over the last ALIGN_WINDOW
    arrivals: jitter only ever delays a frame, so the minimum is the channel's own latency,
    and the sliding window follows a slow drift between the two vehicles' clocks.
    """

    def __init__(self, seq_modulo: int) -> None:
        self.seq_modulo = seq_modulo  # V2V SeqNr's wrap (the DBC's signal width)
        self.offset: int | None = None
        self._lags: deque[int] = deque(maxlen=ALIGN_WINDOW)
        self._last_seq: int | None = None

    def reset(self) -> None:
        self.offset = None
        self._lags.clear()
        self._last_seq = None

    def unwrap(self, seq8: int) -> int:
        if self._last_seq is None:
            return seq8
        step = (seq8 - self._last_seq) % self.seq_modulo
        if step >= self.seq_modulo // 2:  # older than the newest: a late or reordered frame
            step -= self.seq_modulo
        return self._last_seq + step

    def arrived(self, seq: int, rx_tick: int) -> None:
        if self._last_seq is None or seq > self._last_seq:
            self._last_seq = seq
        self._lags.append(rx_tick - seq)
        self.offset = min(self._lags)

    def current(self, tick: int) -> int | None:
        return None if self.offset is None else tick - self.offset


# the profile's input names -> this module's inputs: (attribute, label, config timeout key)
INPUT_NAMES = {"radar": ("radar", "radar", "radar"),
               "speed": ("wheel", "wheel speed", "wheel_speed"),
               "accel": ("imu", "IMU", "imu"), "driver": ("hmi", "HMI", "hmi"),
               "v2v": ("v2v", "V2V", "v2v")}


@dataclass(frozen=True, slots=True)
class Route:
    """Where a received frame goes: its message's bookkeeping, and the mapped inputs it
    feeds (none for a contract frame, which is its input)."""

    part: InputChannel
    mapped: tuple[MappedInput, ...] = ()
    # per mapped input it feeds: (the input, (the message's value index, its field index)..)
    targets: tuple[tuple[MappedInput, tuple[tuple[int, int], ...]], ...] = ()
    feed: Any = None  # the message's VehicleCodec feed (its generated decoder)
    objects: ListRadar | SlotRadar | None = None  # an object radar's header or object frame


class Inputs:
    """Everything received, ready to be sampled by the tick: each input our contract's frame
    or the profile's mapping of the vehicle's own, on the profile's channels."""

    def __init__(self, cfg: VehicleConfig, codec: Codec, pred: PredecessorHistory,
                 profile: Profile | None = None, vehicle: VehicleCodec | None = None) -> None:
        self.cfg = cfg
        self.codec = codec
        self.pred = pred
        self.vehicle = vehicle
        profile = profile or load_profile(DEFAULT_PROFILE)
        self.routes: dict[str, dict[int, Route]] = {ch: {} for ch in profile.channels}
        by_input: dict[str, InputChannel | MappedInput] = {}
        self.objects: ListRadar | SlotRadar | None = None  # the object radar's cycles and choice
        for name, mapping in profile.inputs.items():
            if isinstance(mapping, Contract):
                by_input[name] = self._contract_input(name, mapping)
            elif isinstance(mapping, ObjectsMap | SlotsMap):
                by_input[name] = self._object_input(profile)
            else:
                by_input[name] = self._mapped_input(name, profile)
        self.radar, self.wheel, self.imu, self.v2v, self.hmi = (
            by_input[n] for n in ("radar", "speed", "accel", "v2v", "driver"))
        self.mapped = {n: m for n, m in by_input.items() if isinstance(m, MappedInput)}
        for channel, routes in self.routes.items():  # each message's inputs, resolved once
            for fid, route in list(routes.items()):
                if route.mapped:
                    assert self.vehicle is not None
                    feed = self.vehicle.feeds[channel][fid]
                    routes[fid] = Route(route.part, route.mapped, tuple(
                        (self.mapped[name], pairs) for name, pairs in feed.targets), feed)
        assert isinstance(self.v2v, InputChannel)  # V2V is always the contract's V2V_IN
        self.align = V2vAlignment(codec.modulo("V2V_IN", "SeqNr"))
        self.foreign = 0  # frames on the bus that are not ours to read
        self.tick = 0  # the receiver tick the next sample belongs to
        # the default profile's one channel: a frame whose listener names none is on it
        self.default_channel = next(iter(profile.channels))

    def _contract_input(self, name: str, mapping: Contract) -> InputChannel:
        _attr, label, timeout_key = INPUT_NAMES[name]
        t = self.cfg.timeouts
        ch = InputChannel(label, getattr(t, timeout_key) * self.cfg.ts, t.bad_frames,
                          self.codec.counter_modulo)
        self.routes[mapping.channel][self.codec.frame_id(mapping.message)] = Route(ch)
        return ch

    def _object_input(self, profile: Profile) -> InputChannel:
        """The object radar, either layout: one bookkeeping for all its frames, named as the
        radar input is (its problems are the radar's), timing out as its first message."""
        assert self.vehicle is not None and self.vehicle.objects is not None
        codec = self.vehicle.objects
        timeout = profile.used[(codec.channel, codec.messages[0].name)].timeout
        assert timeout is not None
        part = InputChannel(INPUT_NAMES["radar"][1], timeout, self.cfg.timeouts.bad_frames,
                            NO_COUNTER)
        self.objects = radar_reader(codec, timeout)
        for message in codec.messages:
            self.routes[codec.channel][message.frame_id] = Route(part, objects=self.objects)
        return part

    def _mapped_input(self, name: str, profile: Profile) -> MappedInput:
        assert self.vehicle is not None, "a mapped input needs the profile's VehicleCodec"
        _attr, label, _key = INPUT_NAMES[name]
        parts = []
        for channel, message in self.vehicle.inputs[name].messages:
            used = profile.used[(channel, message)]
            fid = used.message.frame_id
            route = self.routes[channel].get(fid)
            if route is None:
                assert used.timeout is not None
                part = InputChannel(message, used.timeout, self.cfg.timeouts.bad_frames,
                                    used.integrity.modulo)
                route = self.routes[channel][fid] = Route(part)
            parts.append(route.part)
        mapped = MappedInput(label, self.vehicle, name, parts)
        for channel, message in self.vehicle.inputs[name].messages:
            fid = profile.used[(channel, message)].message.frame_id
            old = self.routes[channel][fid]
            self.routes[channel][fid] = Route(old.part, (*old.mapped, mapped))
        return mapped

    @property
    def channels(self) -> list[InputChannel | MappedInput]:
        return [self.radar, self.wheel, self.imu, self.v2v, self.hmi]

    def on_frame(self, arbitration_id: int, data: bytes | bytearray, now: float,
                 channel: str | None = None) -> None:
        route = self.routes[channel or self.default_channel].get(arbitration_id)
        if route is None:
            self.foreign += 1
            return
        if route.mapped:
            self._on_mapped(route, channel or self.default_channel, arbitration_id, data, now)
            return
        if route.objects is not None:
            self._on_objects(route.objects, route.part, arbitration_id, data, now)
            return
        try:
            rec = self.codec.decode(arbitration_id, data)
        except FrameError as err:
            route.part.reject(err.reason)
            return
        self._on_contract(route.part, rec, now)

    def _on_mapped(self, route: Route, channel: str, arbitration_id: int,
                   data: bytes | bytearray, now: float) -> None:
        got = route.feed.fast(data)  # the generated decoder; None: the general path says why
        if got is None:
            assert self.vehicle is not None
            try:
                _feed, *got = self.vehicle.receive(channel, arbitration_id, data)
            except FrameError as err:
                route.part.reject(err.reason)
                return
        counter, values = got
        made = []
        for m, pairs in route.targets:
            value, fields = m.candidate(pairs, values)
            if value is not None and m.absolute:  # the target's own speed: take ours off
                if self.wheel.value is None:
                    route.part.reject("no own speed")
                    return
                ego = self.wheel.value.rear_axle_speed * self.cfg.wheel_radius
                value = dataclasses.replace(value, rel_speed=value.rel_speed - ego)
            if value is not None and (self._implausible(value) or (
                    self._spacing_jump(value, now) if m is self.radar else None)):
                route.part.reject("implausible")
                return
            made.append((m, fields, value))
        if route.part.accept(Received(route.part.name, values, counter), now):  # bookkeeping
            for m, fields, value in made:
                m.take(fields, value)

    def _on_objects(self, radar: ListRadar | SlotRadar, part: InputChannel, arbitration_id: int,
                    data: bytes | bytearray, now: float) -> None:
        """An object radar's frame: a complete cycle's target is the radar's new value."""
        wheel, imu = self.wheel.value, self.imu.value
        speed = wheel.rear_axle_speed * self.cfg.wheel_radius if wheel is not None else 0.0
        target, why = radar.on_frame(arbitration_id, data, now, speed,
                                     imu.yaw_rate if imu is not None else 0.0)
        if why is not None:
            part.reject(why)
            return
        if target is None:  # a good frame of a cycle still open
            return
        if self._implausible(target) or self._spacing_jump(target, now):
            part.reject("implausible")
            return
        part.accept(Received(part.name, target, None), now)

    def _on_contract(self, channel: InputChannel, rec: Received, now: float) -> None:
        problem = self._implausible(rec.value) or (
            self._spacing_jump(rec.value, now) if channel is self.radar else None)
        if problem:
            channel.reject("implausible")
            return
        if channel is self.v2v and not self.v2v.fresh(now):
            self.align.reset()
            self.pred.reset()
        if channel.accept(rec, now) and channel is self.v2v:
            seq = self.align.unwrap(rec.value.seq_nr)
            self.align.arrived(seq, self.tick)
            self.pred.place(seq, rec.value.input)

    def on_message(self, msg: can.Message, now: float, channel: str | None = None) -> None:
        if msg.is_error_frame or msg.is_remote_frame:
            self.foreign += 1
            return
        self.on_frame(msg.arbitration_id, msg.data, now, channel)

    def _spacing_jump(self, value: RadarTarget, now: float) -> str | None:
        prev = self.radar.value
        if prev is None or not (prev.target_valid and value.target_valid) \
                or now - self.radar.rx_time > self.radar.timeout \
                or prev.target_id != value.target_id:
            return None  # nothing to compare with, a new target after a timeout, or another
            # vehicle (the tick's target change)
        expected = prev.spacing + prev.rel_speed * (now - self.radar.rx_time)
        if abs(value.spacing - expected) > self.cfg.limits.spacing_jump:
            return "spacing jump"
        return None

    def _implausible(self, value: Any) -> str | None:
        """Why a decoded value cannot be physical, by its type; None if it can be."""
        rule = PLAUSIBLE.get(type(value))
        return rule(self.cfg, value) if rule is not None else None


def _radar(cfg: VehicleConfig, v: RadarTarget) -> str | None:
    ok = not v.target_valid or 0.0 <= v.spacing <= cfg.limits.spacing_max
    return None if ok else "spacing"


def _wheel(cfg: VehicleConfig, v: WheelSpeed) -> str | None:
    return "speed" if abs(v.rear_axle_speed * cfg.wheel_radius) > cfg.limits.speed_max else None


def _imu(_cfg: VehicleConfig, v: ImuAccel) -> str | None:
    return "accel" if abs(v.long_accel) > ACCEL_PLAUSIBLE else None


def _v2v(cfg: VehicleConfig, v: V2vState) -> str | None:
    return "v2v" if v.speed > cfg.limits.speed_max or abs(v.accel) > ACCEL_PLAUSIBLE else None


# each input type's physical plausibility rule (frames without one, e.g. the HMI, pass)
PLAUSIBLE: dict[type, Callable[[VehicleConfig, Any], str | None]] = {
    RadarTarget: _radar, WheelSpeed: _wheel, ImuAccel: _imu, V2vState: _v2v}


def sample_inputs(inputs: Inputs, tick: int, missed: int, now: float,
                  internal_fault: Reason | None) -> Sample:
    """The freshest valid value of every input at ``now``, for tick ``tick``."""
    ego = inputs.radar.problem(now) or inputs.wheel.problem(now) or inputs.imu.problem(now)
    v2v_fresh = inputs.v2v.fresh(now)
    return Sample(
        tick=tick, missed=missed,
        radar=_radar_now(inputs, now) if inputs.radar.fresh(now) else None,
        wheel=inputs.wheel.value if inputs.wheel.fresh(now) else None,
        imu=inputs.imu.value if inputs.imu.fresh(now) else None,
        v2v=inputs.v2v.value if v2v_fresh else None,
        v2v_index=inputs.align.current(tick) if v2v_fresh else None,
        hmi=inputs.hmi.value if inputs.hmi.fresh(now) else None,
        ego_problem=ego, v2v_problem=inputs.v2v.problem(now), internal_fault=internal_fault,
    )


def _radar_now(inputs: Inputs, now: float) -> RadarTarget:
    """The radar's target at ``now``. An object radar's cycle (50 ms and more) is several
    ticks: between two, its spacing is carried forward at its relative speed, so the law
    sees a spacing that moves each tick, not a step each cycle."""
    value: RadarTarget = inputs.radar.value
    if inputs.objects is None or not value.target_valid:
        return value
    age = now - inputs.radar.rx_time
    return dataclasses.replace(value, spacing=max(0.0, value.spacing + value.rel_speed * age))


def stall_fault(cfg: VehicleConfig, missed: int) -> Reason | None:
    """A tick loop that missed the actuator's timeout has lost it: the drive-by-wire stopped
    taking our setpoints meanwhile and is in its own fallback."""
    if missed < cfg.timeouts.actuator:
        return None
    return Reason(Code.TICK_LOOP_STALLED,
                  f"tick loop stalled {missed} ticks ({missed * cfg.ts * 1000:.0f} ms, actuator "
                  f"timeout {cfg.timeouts.actuator * cfg.ts * 1000:.0f} ms)")
