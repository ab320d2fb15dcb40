"""A vehicle profile at run time: its frames to the controller's typed inputs and back.

``VehicleCodec(profile, wheel_radius)`` decodes a received vehicle frame (channel, frame ID,
payload) into its mapped signals in SI units, checking length, integrity and DBC ranges as
``cacc.contract.Codec`` does for our own frames (``FrameError`` with the same reasons), and
assembles each input's typed value (``RadarTarget``, ``WheelSpeed``, ...) from the newest
parts of the messages it spans. The other way, it encodes the setpoint into the car's
request frame, and, for the bench, the inputs into the car's sensor frames. Contract frames
(``contract: ...`` in the profile) stay ``Codec``'s. Pure: no I/O, no clock.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from . import physical
from .contract import DriverHmi, ImuAccel, RadarTarget, WheelSpeed
from .errors import FrameError
from .message_codec import MessageCodec
from .modes import Mode
from .profile import (
    AccelMap,
    Contract,
    DriverMap,
    ObjectsMap,
    Profile,
    RadarMap,
    SetpointMap,
    SignalRef,
    SlotsMap,
    SpeedMap,
)
from .radar_list import ObjectListCodec
from .radar_slots import ObjectCodec, SlotCodec
from .vehicle_compiled import Decode, decoder


@dataclass(frozen=True)
class Part:
    """Which signals of one message an input reads, and how each becomes its SI value."""

    codec: MessageCodec
    names: tuple[str, ...]
    convert: tuple[Callable[[float], float], ...]


def _flag(ref: SignalRef) -> Callable[[float], float]:
    """A flag's physical value -> 1.0 (on) or 0.0: the listed raw values, above a level, or
    any value but zero."""
    if ref.equals is not None:
        scale = float(ref.signal.scale)
        offset = float(ref.signal.offset)
        raws = ref.equals
        return lambda v: 1.0 if round((v - offset) / scale) in raws else 0.0
    if ref.above is not None:
        level = float(ref.above)
        return lambda v: 1.0 if v > level else 0.0
    return lambda v: 1.0 if v != 0.0 else 0.0


def _flag_value(ref: SignalRef, on: bool) -> float:
    """The physical value that makes flag ``ref`` read ``on`` (the bench's side)."""
    scale, offset = float(ref.signal.scale), float(ref.signal.offset)
    if ref.equals is not None:
        if on:
            return min(ref.equals) * scale + offset
        off = next(r for r in range(1 << ref.signal.length) if r not in ref.equals)
        return off * scale + offset
    if ref.above is not None:
        return float(ref.above) + scale if on else float(ref.above)
    return scale + offset if on else 0.0




@dataclass(frozen=True)
class Field:
    """One mapped signal of an input: its key in the profile and its conversions."""

    key: str
    ref: SignalRef
    to_si: Callable[[float], float]  # DBC physical -> the controller's SI (a flag: 0 or 1)
    from_si: Callable[[float], float]  # the other way, for the bench's sensor frames
    # for the generated decoder: "level" and its SI factor, or "flag" and (equals, above,
    # the value while on)
    kind: str = "level"
    how: Any = 1.0


def _level(quantity: str, ref: SignalRef, radius: float, sign: float = 1.0) -> Field:
    f = sign * physical.factor(quantity, ref.unit or "", radius)
    return Field(ref.key, ref, lambda v: v * f, lambda v: v / f, "level", f)


def _flagged(ref: SignalRef) -> Field:
    return Field(ref.key, ref, _flag(ref), lambda on: _flag_value(ref, on >= 0.5), "flag",
                 (ref.equals, ref.above, 1.0))


def _gas(ref: SignalRef, radius: float) -> Field:
    if not ref.flag:
        return _level("percent", ref, radius)
    on = _flag(ref)
    return Field(ref.key, ref, lambda v: 100.0 * on(v), lambda g: _flag_value(ref, g > 0.0),
                 "flag", (ref.equals, ref.above, 100.0))


@dataclass(frozen=True)
class MappedInput:
    """An input the profile maps signal by signal: its fields and how they make its value."""

    name: str
    fields: tuple[Field, ...]
    build: Callable[[list[float]], Any]  # the fields' SI values, in order -> typed value
    split: Callable[[Any], list[float]]  # typed value -> the fields' SI values (the bench)
    # the radar's speed signal is the target's own: its rel_speed holds that until the
    # receiver takes its own speed off (``caccd.inputs``), and the bench adds it
    absolute: bool = False

    @property
    def messages(self) -> tuple[tuple[str, str], ...]:
        """(channel, message) of each message this input spans, in field order."""
        return tuple(dict.fromkeys((f.ref.channel, f.ref.message.name) for f in self.fields))


def _mapped(name: str, m: object, radius: float) -> MappedInput:
    if isinstance(m, RadarMap):
        return _radar(name, m, radius)
    if isinstance(m, SpeedMap):
        n = len(m.signals)
        return MappedInput(name, tuple(_level("speed", s, radius) for s in m.signals),
                           lambda v: WheelSpeed(sum(v) / n / radius),
                           lambda w: [w.rear_axle_speed * radius] * n)
    if isinstance(m, AccelMap):
        if m.yaw_rate is None:
            return MappedInput(name, (_level("accel", m.signal, radius, m.sign),),
                               lambda v: ImuAccel(v[0]), lambda a: [a.long_accel])
        return MappedInput(name, (_level("accel", m.signal, radius, m.sign),
                                  _level("yaw_rate", m.yaw_rate, radius)),
                           lambda v: ImuAccel(v[0], v[1]), lambda a: [a.long_accel, a.yaw_rate])
    assert isinstance(m, DriverMap)
    fields = [_flagged(m.engage), _flagged(m.cancel), _flagged(m.brake)]
    if m.gas is not None:
        fields.append(_gas(m.gas, radius))
    return MappedInput(
        name, tuple(fields),
        lambda v: DriverHmi(v[0] >= 0.5, v[1] >= 0.5, v[2] >= 0.5, v[3] if len(v) > 3 else 0.0),
        lambda h: [float(h.engage_request), float(h.disengage_request), float(h.brake_pedal),
                   *([h.gas_pedal] if len(fields) > 3 else [])])


def _count(ref: SignalRef) -> Field:
    """A signal read as the number it is (an ID): no unit, no conversion."""
    return Field(ref.key, ref, lambda v: v, lambda v: v, "level", 1.0)


def _radar(name: str, m: RadarMap, radius: float) -> MappedInput:
    """The target from its spacing and speed, and where mapped its validity and ID."""
    fields = [_level("distance", m.spacing, radius), _level("speed", m.rel_speed, radius)]
    at_valid = at_id = None
    if m.valid is not None:
        at_valid = len(fields)
        fields.append(_flagged(m.valid))
    if m.target_id is not None:
        at_id = len(fields)
        fields.append(_count(m.target_id))

    def build(v: list[float]) -> RadarTarget:
        return RadarTarget(at_valid is None or v[at_valid] >= 0.5, v[0], v[1],
                           0 if at_id is None else round(v[at_id]))

    def split(r: RadarTarget) -> list[float]:
        out = [r.spacing, r.rel_speed]
        if at_valid is not None:
            out.append(float(r.target_valid))
        if at_id is not None:
            out.append(float(r.target_id))
        return out

    return MappedInput(name, tuple(fields), build, split, m.absolute)


@dataclass(frozen=True)
class Decoded:
    message: str
    counter: int | None
    values: dict[str, float]  # field key -> SI value, for every input the message feeds


@dataclass(frozen=True)
class Feed:
    """A received vehicle message: its codec and the fields it carries."""

    codec: MessageCodec
    fields: tuple[Field, ...]
    names: tuple[str, ...]  # the fields' signal names, in order
    inputs: tuple[str, ...]  # the inputs it feeds
    # per input it feeds: (its name, (this feed's value index, the input's field index)...)
    targets: tuple[tuple[str, tuple[tuple[int, int], ...]], ...]
    fast: Decode  # the generated decoder (cacc.vehicle_compiled)


class VehicleCodec:
    def __init__(self, profile: Profile, wheel_radius: float) -> None:
        self.profile = profile
        self.wheel_radius = wheel_radius
        self.codecs = {k: MessageCodec(u) for k, u in profile.used.items()}
        self.inputs = {name: _mapped(name, m, wheel_radius) for name, m in profile.inputs.items()
                       if not isinstance(m, Contract | ObjectsMap | SlotsMap)}
        radar = profile.inputs.get("radar")
        # an object radar's codec, either layout (cacc.radar_list, cacc.radar_slots)
        self.objects: ObjectCodec | None = None
        if isinstance(radar, ObjectsMap):
            self.objects = ObjectListCodec(radar, self.codecs, wheel_radius)
        elif isinstance(radar, SlotsMap):
            self.objects = SlotCodec(radar, self.codecs, wheel_radius)
        self.feeds: dict[str, dict[int, Feed]] = {}
        for (channel, msg), codec in self.codecs.items():
            fields = [f for i in self.inputs.values() for f in i.fields
                      if (f.ref.channel, f.ref.message.name) == (channel, msg)]
            if not fields:
                continue  # a message we send
            feeds = self.feeds.setdefault(channel, {})
            fed = tuple(n for n, i in self.inputs.items() if (channel, msg) in i.messages)
            targets = tuple((n, tuple((fields.index(f), j)
                                      for j, f in enumerate(self.inputs[n].fields)
                                      if f in fields)) for n in fed)
            fast = decoder(msg, codec.length, codec.integrity, codec.frame_id,
                           [(f.ref.signal, f.kind, f.how) for f in fields])
            feeds[codec.frame_id] = Feed(codec, tuple(fields),
                                         tuple(f.ref.signal.name for f in fields), fed,
                                         targets, fast)
        self.setpoint = profile.setpoint if isinstance(profile.setpoint, SetpointMap) else None
        if self.setpoint is not None:
            sp = self.setpoint
            self._request = self.codecs[(sp.accel.channel, sp.accel.message.name)]
            self._request_pack = self._request.packer(
                (sp.accel.signal.name, *(sig.name for sig, _w in sp.bits)))
            self._request_factor = physical.factor("accel", sp.accel.unit or "", 1.0)
        # the request frame's ID kind, for the frame we build from its payload
        self.setpoint_extended = bool(self.setpoint and
                                      self.setpoint.accel.message.is_extended_frame)

    def received_ids(self, channel: str) -> list[tuple[int, bool]]:
        """(frame ID, extended) of every vehicle message received on ``channel``."""
        out = [(fid, feed.codec.message.is_extended_frame)
               for fid, feed in self.feeds.get(channel, {}).items()]
        if self.objects is not None and self.objects.channel == channel:
            out += [(c.frame_id, c.message.is_extended_frame) for c in self.objects.messages]
        return out

    # -- receive ------------------------------------------------------------------------------

    def receive(self, channel: str, frame_id: int, data: bytes | bytearray
                ) -> tuple[Feed, int | None, tuple[float, ...]]:
        """The daemon's path: (the message's feed, its counter, its fields' SI values in the
        feed's order); FrameError, with its reason, for a frame that must not be used."""
        feed = self.feeds.get(channel, {}).get(frame_id)
        if feed is None:
            raise FrameError(f"frame 0x{frame_id:X} on {channel} is not in the profile",
                             "unknown")
        got = feed.fast(data)
        if got is not None:
            return feed, got[0], got[1]
        raw, counter = feed.codec.decode(data, feed.names)  # raises with the reason
        return feed, counter, tuple(f.to_si(v) for f, v in zip(feed.fields, raw, strict=True))

    def decode(self, channel: str, frame_id: int, data: bytes | bytearray) -> Decoded:
        feed = self.feeds.get(channel, {}).get(frame_id)
        if feed is None:
            raise FrameError(f"frame 0x{frame_id:X} on {channel} is not in the profile",
                             "unknown")
        raw, counter = feed.codec.decode(data, feed.names)
        return Decoded(feed.codec.name, counter,
                       {f.key: f.to_si(v) for f, v in zip(feed.fields, raw, strict=True)})

    def build(self, name: str, values: Mapping[str, float]) -> Any | None:
        """Input ``name``'s typed value from its fields' newest SI values; None while a
        field has none yet."""
        mapped = self.inputs[name]
        try:
            return mapped.build([values[f.key] for f in mapped.fields])
        except KeyError:
            return None

    # -- send ---------------------------------------------------------------------------------

    def encode_setpoint(self, mode: Mode, engaged: bool, takeover: bool, command: float,
                        counter: int) -> tuple[str, int, bytes]:
        """(channel, frame ID, payload) of the car's acceleration request."""
        sp = self.setpoint
        assert sp is not None, "the profile's setpoint is the contract's"
        codec = self._request
        words = {"engaged": float(engaged), "takeover": float(takeover),
                 "braking": float(engaged and command < 0.0), "mode": float(int(mode))}
        values = [command / self._request_factor]
        values += [words[what] if isinstance(what, str) else float(what) for _s, what in sp.bits]
        data = self._request_pack(*values)
        if data is None:  # a value that is not finite: the general path says which
            return sp.accel.channel, codec.frame_id, codec.encode(
                dict(zip((sp.accel.signal.name, *(s.name for s, _w in sp.bits)), values,
                         strict=True)), counter)
        codec.integrity.protect(data, counter, codec.frame_id, zeroed=True)
        return sp.accel.channel, codec.frame_id, bytes(data)

    def decode_setpoint(self, data: bytes | bytearray
                        ) -> tuple[float, dict[str, float], int | None]:
        """The bench's side: (command in m/s^2, the other mapped bits by word or signal,
        the counter); FrameError as for any received frame."""
        sp = self.setpoint
        assert sp is not None
        codec = self.codecs[(sp.accel.channel, sp.accel.message.name)]
        names = (sp.accel.signal.name, *(s.name for s, _w in sp.bits))
        raw, counter = codec.decode(data, names)
        f = physical.factor("accel", sp.accel.unit or "", 1.0)
        bits = {(w if isinstance(w, str) else s.name): v
                for (s, w), v in zip(sp.bits, raw[1:], strict=True)}
        return raw[0] * f, bits, counter

    def signals_for(self, values: Mapping[str, Any],
                    only: set[tuple[str, str]] | None = None
                    ) -> dict[tuple[str, str], dict[str, float]]:
        """The bench's side: the signals (DBC units) of each message carrying typed
        ``values`` (by input name), keyed (channel, message); ``only`` those messages."""
        per_message: dict[tuple[str, str], dict[str, float]] = {}
        for name, value in values.items():
            mapped = self.inputs[name]
            if mapped.absolute and "speed" in values:  # the target's own speed: add ours
                ego = values["speed"].rear_axle_speed * self.wheel_radius
                value = dataclasses.replace(value, rel_speed=value.rel_speed + ego)
            for f, si in zip(mapped.fields, mapped.split(value), strict=True):
                key = (f.ref.channel, f.ref.message.name)
                if only is not None and key not in only:
                    continue
                signals = per_message.setdefault(key, {})
                # flags sharing one value-table signal (SET, CANCEL): an off one leaves
                # the signal to the others
                if f.ref.flag and si < 0.5 and f.ref.signal.name in signals:
                    continue
                signals[f.ref.signal.name] = f.from_si(si)
        return per_message

    def encode_inputs(self, values: Mapping[str, Any], counters: Mapping[str, int]
                      ) -> list[tuple[str, int, bytes]]:
        """The bench's side: the sensor frames carrying typed ``values`` (by input name), one
        (channel, frame ID, payload) per received message, each with its counter."""
        out = []
        for key, signals in self.signals_for(values).items():
            codec = self.codecs[key]
            out.append((key[0], codec.frame_id, codec.encode(signals, counters.get(key[1], 0))))
        return out
