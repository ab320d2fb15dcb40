"""An object radar's frames in the fixed track slot layout (the Delphi ESR class), both ways.

``SlotCodec(slots_map, codecs, wheel_radius)`` reads one slot's frame (its track's distance,
lateral position, speeds, motion, and its valid and new-track bits), checked as any mapped
vehicle frame is (length, its alive counter and checksum, DBC ranges). ``SlotRadar`` keeps
the slots' tracks (``cacc.objects.SlotTracker``: a new-track bit, or a slot that turns
valid, is a new object), checks each slot's alive counter, and when the last slot's frame
closes a cycle picks the in-path target (``cacc.target_select``): the single target the
daemon's tick reads. ``SlotAssigner`` is the bench's side: how a slot radar puts the
objects it sees into its slots. Pure: frames and their receive times in, no I/O, no clock.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from . import physical
from .contract import RadarTarget, check_counter
from .errors import FrameError
from .message_codec import MessageCodec
from .objects import Motion, RadarObject, SlotTracker
from .profile import SignalRef, SlotRefs, SlotsMap
from .radar_list import ListRadar, MotionMap, ObjectListCodec, select_target
from .target_select import Choice
from .vehicle_compiled import Decode, decoder


@dataclass(frozen=True)
class SlotFrame:
    """One slot's frame, decoded: SI units, motion through the profile's map."""

    slot: int
    counter: int | None
    valid: bool
    new_track: bool
    long_dist: float
    lat_dist: float
    rel_speed: float
    lat_speed: float
    motion: Motion


def _order(s: SlotRefs) -> list[tuple[SignalRef, str | None]]:
    """A slot's signals as its frame carries them, with each one's quantity."""
    out: list[tuple[SignalRef, str | None]] = [
        (s.valid, None), (s.new_track, None), (s.long_dist, "distance"),
        (s.lat_dist, "distance"), (s.rel_speed, "speed")]
    if s.lat_speed is not None:
        out.append((s.lat_speed, "speed"))
    if s.motion is not None:
        out.append((s.motion, None))
    return out


class SlotCodec:
    def __init__(self, m: SlotsMap, codecs: Mapping[tuple[str, str], MessageCodec],
                 wheel_radius: float) -> None:
        self.map = m
        self.channel = m.slots[0].valid.channel
        self.messages = tuple(codecs[(s.valid.channel, s.valid.message.name)] for s in m.slots)
        self.slot_of = {c.frame_id: k for k, c in enumerate(self.messages)}
        # each slot's own motion signal, read through the profile's one map
        self.motion = [None if s.motion is None else MotionMap(m.motions, s.motion)
                       for s in m.slots]
        self.names: list[tuple[str, ...]] = []
        self.factors: list[tuple[float, ...]] = []
        self._fast: list[Decode] = []
        for s, codec in zip(m.slots, self.messages, strict=True):
            order = _order(s)
            f = tuple(1.0 if q is None else physical.factor(q, r.unit or "", wheel_radius)
                      for r, q in order)
            self.names.append(tuple(r.signal.name for r, _q in order))
            self.factors.append(f)
            self._fast.append(decoder(codec.name, codec.length, codec.integrity, codec.frame_id,
                                      [(r.signal, "level", k) for (r, _q), k in
                                       zip(order, f, strict=True)]))

    @property
    def last(self) -> int:
        """The slot whose frame closes a cycle."""
        return len(self.messages) - 1

    def decode(self, frame_id: int, data: bytes | bytearray) -> SlotFrame:
        """One slot's frame; FrameError if unusable."""
        k = self.slot_of[frame_id]
        got = self._fast[k](data)  # the generated decoder; None: the general path says why
        if got is None:
            raw, counter = self.messages[k].decode(data, self.names[k])
            v = tuple(x * f for x, f in zip(raw, self.factors[k], strict=True))
        else:
            counter, v = got
        s = self.map.slots[k]
        lat_speed = v[5] if s.lat_speed is not None else 0.0
        mm = self.motion[k]
        motion = Motion.UNKNOWN if mm is None else mm.read(v[-1])
        return SlotFrame(k, counter, v[0] >= 0.5, v[1] >= 0.5, v[2], v[3], v[4], lat_speed,
                         motion)

    def encode(self, slots: Sequence[tuple[RadarObject | None, bool]], counter: int
               ) -> list[tuple[int, bytes]]:
        """The bench's side: one cycle, every slot's frame in slot order, (frame ID,
        payload); ``slots``: each slot's object (None: empty) and whether it is new."""
        out = []
        for k, (obj, new) in enumerate(slots):
            codec, names, f = self.messages[k], self.names[k], self.factors[k]
            si = [0.0, 0.0, 0.0, 0.0, 0.0] if obj is None else \
                [1.0, float(new), obj.long_dist, obj.lat_dist, obj.rel_speed]
            s = self.map.slots[k]
            if s.lat_speed is not None:
                si.append(0.0 if obj is None else obj.lat_speed)
            values = {n: x / g for n, x, g in zip(names, si, f, strict=False)}
            mm = self.motion[k]
            if mm is not None:  # an empty slot's motion: raw 0
                values[names[-1]] = mm.value_of_raw(0) if obj is None else mm.value(obj.motion)
            out.append((codec.frame_id, codec.encode(values, counter)))
        return out


class SlotRadar:
    """A slot radar as a single target: its slots' tracks, each cycle's in-path target.
    What the daemon's radar input and the monitor read."""

    def __init__(self, codec: SlotCodec, timeout: float) -> None:
        self.codec = codec
        self.tracks = SlotTracker(len(codec.messages), timeout)
        self.timeout = timeout
        self.choice = Choice()
        self.objects: list[RadarObject] = []  # the newest complete cycle's
        self._counters: dict[int, tuple[int, float]] = {}  # slot -> (counter, when)

    def on_frame(self, frame_id: int, data: bytes | bytearray, now: float, speed: float,
                 yaw_rate: float) -> tuple[RadarTarget | None, str | None]:
        """(the target of the cycle this frame closes, or None; why the frame is not used,
        or None: FrameError's reason, or the slot counter's ``repeated``/``reordered``)."""
        try:
            f = self.codec.decode(frame_id, data)
        except FrameError as err:
            return None, err.reason
        if f.counter is not None:
            last = self._counters.get(f.slot)
            if last is not None:
                modulo = self.codec.messages[f.slot].integrity.modulo
                seq = check_counter(f.counter, last[0], modulo, now - last[1] <= self.timeout)
                if seq.stale is not None:
                    return None, seq.stale
            self._counters[f.slot] = (f.counter, now)
        self.tracks.update(f.slot, f.valid, f.new_track, now, f.long_dist, f.lat_dist,
                           f.rel_speed, f.lat_speed, f.motion)
        if f.slot != self.codec.last:
            return None, None
        self.objects = self.tracks.objects(now)
        self.choice, target = select_target(self.objects, self.choice, speed, yaw_rate,
                                            self.codec.map.in_path)
        return target, None


class SlotAssigner:
    """The bench's slot radar: an object keeps its slot while it is seen, and, as a radar's
    tracker coasts a track it missed, for ``hold`` cycles after, at its last values; a new
    object takes the lowest free slot, nearest first, and is flagged new in its first
    frame; objects beyond the slots are not reported."""

    def __init__(self, slots: int, hold: int = 2) -> None:
        self.slots, self.hold = slots, hold
        self.slot_of: dict[int, int] = {}  # object ID -> its slot
        self.last: dict[int, tuple[RadarObject, int]] = {}  # ID -> last seen, cycles missed

    def assign(self, objects: Sequence[RadarObject]) -> list[tuple[RadarObject | None, bool]]:
        seen = {o.id: o for o in objects}
        for i, (o, missed) in list(self.last.items()):
            if i not in seen:
                if missed >= self.hold:
                    del self.last[i], self.slot_of[i]
                else:
                    self.last[i] = (o, missed + 1)
        out: list[tuple[RadarObject | None, bool]] = [(None, False)] * self.slots
        for i, k in self.slot_of.items():
            out[k] = (seen.get(i, self.last[i][0]), False)
        free = [k for k in range(self.slots) if k not in self.slot_of.values()]
        for o in sorted((o for o in objects if o.id not in self.slot_of),
                        key=lambda o: o.long_dist):
            if not free:
                break
            k = free.pop(0)
            self.slot_of[o.id] = k
            out[k] = (o, True)
        for i, o in seen.items():
            if i in self.slot_of:
                self.last[i] = (o, 0)
        return out


ObjectCodec = ObjectListCodec | SlotCodec  # an object radar's frames, either layout


def radar_reader(codec: ObjectCodec, timeout: float) -> ListRadar | SlotRadar:
    """The reader of an object radar's frames, by its layout."""
    if isinstance(codec, ObjectListCodec):
        return ListRadar(codec, timeout)
    return SlotRadar(codec, timeout)
