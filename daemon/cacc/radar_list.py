"""An object radar's frames in the list layout (the ARS408 class), both ways.

``ObjectListCodec(objects_map, codecs, wheel_radius)`` reads a cycle's header (its object
count and cycle counter) and each object frame (``cacc.objects.RadarObject`` in SI units,
its motion from the DBC's dynamic-property values as the profile maps them), checking each
frame as any mapped vehicle frame is checked (length, integrity, DBC ranges). The other way,
for the bench, it encodes one cycle: the header, then a frame per object. ``ListRadar``
assembles the cycles (``cacc.objects.ListAssembler``) and picks each complete cycle's
in-path target (``cacc.target_select``): the single target the daemon's tick reads. Pure:
frames and their receive times in, no I/O, no clock.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from . import physical
from .contract import RadarTarget
from .errors import FrameError
from .message_codec import MessageCodec
from .objects import ListAssembler, Motion, RadarObject
from .profile import ObjectsMap, SignalRef
from .target_select import Choice, InPath, select
from .vehicle_compiled import decoder

CYCLE, COUNT = 0, 1  # the header values' order as ``header`` returns them


class MotionMap:
    """A motion signal's physical value <-> ``Motion``, through the profile's map of its raw
    values (either layout)."""

    def __init__(self, motions: Sequence[tuple[int, Motion]], ref: SignalRef) -> None:
        self.motions = dict(motions)
        self.raw_of = {motion: raw for raw, motion in reversed(motions)}  # first raw wins
        self.scale, self.offset = float(ref.signal.scale), float(ref.signal.offset)
        self.length = ref.signal.length

    def read(self, value: float) -> Motion:
        return self.motions.get(round((value - self.offset) / self.scale), Motion.UNKNOWN)

    def value(self, motion: Motion) -> float:
        """The bench's side: a motion the profile does not map gets the first unmapped raw."""
        raw = self.raw_of.get(motion)
        if raw is None:
            raw = next(r for r in range(1 << self.length) if r not in self.motions)
        return self.value_of_raw(raw)

    def value_of_raw(self, raw: int) -> float:
        return raw * self.scale + self.offset


class ObjectListCodec:
    def __init__(self, m: ObjectsMap, codecs: Mapping[tuple[str, str], MessageCodec],
                 wheel_radius: float) -> None:
        self.map = m
        self.channel = m.id.channel
        self.head = codecs[(m.count.channel, m.count.message.name)]
        self.frame = codecs[(m.id.channel, m.id.message.name)]
        self.messages = (self.head, self.frame)  # the header's first: its timeout is the radar's
        self.head_names = (m.cycle.signal.name, m.count.signal.name)
        refs = [m.id, m.long_dist, m.lat_dist, m.rel_speed]
        quantities = [None, "distance", "distance", "speed"]
        if m.lat_speed is not None:
            refs.append(m.lat_speed)
            quantities.append("speed")
        # the motion signal's index among the frame's values, with its map; None: not sent
        self.motion: tuple[int, MotionMap] | None = None
        if m.motion is not None:
            self.motion = (len(refs), MotionMap(m.motions, m.motion))
            refs.append(m.motion)
            quantities.append(None)
        self.frame_names = tuple(r.signal.name for r in refs)
        self.factors = tuple(1.0 if q is None else physical.factor(q, r.unit or "", wheel_radius)
                             for q, r in zip(quantities, refs, strict=True))
        self._fast = decoder(self.frame.name, self.frame.length, self.frame.integrity,
                             self.frame.frame_id,
                             [(r.signal, "level", f) for r, f in zip(refs, self.factors,
                                                                      strict=True)])
        self.modulo = 1 << m.cycle.signal.length  # the cycle counter's wrap

    def header(self, data: bytes | bytearray) -> tuple[int, int]:
        """(cycle counter, object count) of a header frame; FrameError if unusable."""
        (cycle, count), _c = self.head.decode(data, self.head_names)
        return round(cycle), round(count)

    def object(self, data: bytes | bytearray) -> RadarObject:
        """One object frame's object; FrameError if unusable."""
        got = self._fast(data)  # the generated decoder; None: the general path says why
        if got is None:
            raw, _c = self.frame.decode(data, self.frame_names)
            v: tuple[float, ...] = tuple(x * f for x, f in zip(raw, self.factors, strict=True))
        else:
            v = got[1]
        motion = Motion.UNKNOWN
        if self.motion is not None:
            at, motions = self.motion
            motion = motions.read(v[at])
        lat_speed = v[4] if self.map.lat_speed is not None else 0.0
        return RadarObject(round(v[0]), v[1], v[2], v[3], lat_speed, motion)

    def encode(self, objects: Sequence[RadarObject], cycle: int, counter: int = 0
               ) -> list[tuple[int, bytes]]:
        """The bench's side: one cycle's frames, (frame ID, payload), the header first."""
        head = {self.head_names[CYCLE]: float(cycle % self.modulo),
                self.head_names[COUNT]: float(len(objects))}
        out = [(self.head.frame_id, self.head.encode(head, counter))]
        for o in objects:
            out.append((self.frame.frame_id, self.frame.encode(self.signals(o), counter)))
        return out

    def signals(self, o: RadarObject) -> dict[str, float]:
        """One object's frame signals, DBC units."""
        si = [float(o.id), o.long_dist, o.lat_dist, o.rel_speed]
        if self.map.lat_speed is not None:
            si.append(o.lat_speed)
        out = {n: v / f for n, v, f in zip(self.frame_names, si, self.factors, strict=False)}
        if self.motion is not None:
            at, motions = self.motion
            out[self.frame_names[at]] = motions.value(o.motion)
        return out


class ListRadar:
    """A list radar as a single target: its frames assembled into cycles, each complete
    cycle's in-path target chosen. What the daemon's radar input and the monitor read."""

    def __init__(self, codec: ObjectListCodec, timeout: float) -> None:
        self.codec = codec
        self.head_id, self.frame_id = codec.head.frame_id, codec.frame.frame_id
        self.cycles = ListAssembler(codec.modulo, timeout)
        self.choice = Choice()
        self.objects: list[RadarObject] = []  # the newest complete cycle's

    def on_frame(self, frame_id: int, data: bytes | bytearray, now: float, speed: float,
                 yaw_rate: float) -> tuple[RadarTarget | None, str | None]:
        """(the target of the cycle this frame completes, or None; why the frame is not
        used, or None: FrameError's reason, or the cycle fault's code)."""
        before = dict(self.cycles.faults)
        try:
            if frame_id == self.head_id:
                cycle, count = self.codec.header(data)
                done = self.cycles.header(count, cycle, now)
            else:
                done = self.cycles.object(self.codec.object(data))
        except FrameError as err:
            return None, err.reason
        fault = next((code for code, n in self.cycles.faults.items()
                      if n != before.get(code, 0)), None)
        if fault is not None:
            return None, fault.value
        if done is None:
            return None, None
        self.objects = done
        self.choice, target = select_target(done, self.choice, speed, yaw_rate,
                                            self.codec.map.in_path)
        return target, None


def select_target(objects: Sequence[RadarObject], last: Choice, speed: float, yaw_rate: float,
                  in_path: InPath) -> tuple[Choice, RadarTarget]:
    """A complete cycle's in-path choice, and the single target the tick reads from it
    (either layout)."""
    c = select(objects, last, speed, yaw_rate, in_path)
    if c.target is None:
        return c, RadarTarget(False, 0.0, 0.0, 0)
    return c, RadarTarget(True, c.spacing, c.rel_speed, c.target)
