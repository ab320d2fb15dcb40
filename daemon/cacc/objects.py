"""Object radars: what a radar reports each measurement cycle, in the two layouts automotive
radars use, gathered into one list of objects per cycle.

* **A list per cycle** (the Continental ARS408 class): a header frame with the number of
  objects and a cycle counter, then one frame per object, keyed by the radar's object ID.
  A cycle is complete when its count is reached; the next header closes it too, and a
  cycle closed short is incomplete. A repeated or reordered cycle counter, an object frame
  with no cycle open and one beyond the count are bad frames, each with its own code.
* **Fixed track slots** (the Delphi ESR class and many car makers' radars): one message
  per slot, each with a valid bit and a new-track bit. A slot's object is the slot and its
  track's generation: a new-track bit, or a slot that turns valid, starts a new object with
  a new ID. A slot not heard from within its timeout expires.

Pure: decoded frames and their times in, objects out; no clock, no I/O. The daemon's
inputs feed these from the radar's frames, the in-path selection (``cacc.target_select``)
reads the objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum, StrEnum

from .contract import check_counter


class Motion(Enum):
    """What the radar says the object does (ARS408's Obj_DynProp, grouped)."""

    MOVING = "moving"  # along our direction
    STATIONARY = "stationary"  # never seen moving
    ONCOMING = "oncoming"
    STOPPED = "stopped"  # seen moving, now standing (a queue's end: a valid target)
    UNKNOWN = "unknown"


@dataclass(frozen=True)
class RadarObject:
    id: int  # unique while the object lives (the radar's ID, or slot and generation)
    long_dist: float  # m, ahead of the sensor
    lat_dist: float  # m, left of the sensor's axis
    rel_speed: float  # m/s, longitudinal, the object's speed minus ours
    lat_speed: float = 0.0  # m/s, leftwards
    motion: Motion = Motion.UNKNOWN


class CycleFault(StrEnum):
    """Why a list radar's frame or cycle was not used: codes, counted per kind."""

    INCOMPLETE = "incomplete"  # closed before its count was reached: the next header came
    REPEATED = "repeated"  # the same cycle counter as the newest cycle
    REORDERED = "reordered"  # a cycle counter behind the newest
    ORPHAN = "orphan"  # an object frame before any header
    OVERFLOW = "overflow"  # an object frame beyond its header's count
    DUPLICATE = "duplicate"  # an object ID twice in one cycle


@dataclass
class ListAssembler:
    """One list radar's cycles. ``timeout``: s after which a cycle counter is taken as it
    comes (``check_counter``); ``modulo``: the counter's cycle (its DBC width)."""

    modulo: int
    timeout: float
    faults: dict[CycleFault, int] = field(default_factory=dict)
    cycles: int = 0  # complete cycles
    lost: int = 0  # cycle counters skipped
    _counter: int | None = None  # the newest accepted cycle's counter
    _at: float = float("-inf")  # when its header came
    _count: int = 0  # objects the open cycle announced
    _objects: list[RadarObject] | None = None  # the open cycle, None: none is
    _ids: set[int] = field(default_factory=set)
    _refused: bool = False  # the open cycle's header was refused: swallow its objects

    def header(self, count: int, counter: int, now: float) -> list[RadarObject] | None:
        """A cycle's header: opens it (and closes an open one as incomplete). Returns the
        new cycle at once when it announces no objects."""
        if self._objects is not None:
            self._fault(CycleFault.INCOMPLETE)
        self._objects, self._ids, self._refused = None, set(), False
        if self._counter is not None:
            seq = check_counter(counter, self._counter, self.modulo,
                                now - self._at <= self.timeout)
            if seq.stale is not None:
                self._fault(CycleFault(seq.stale))
                self._refused = True
                return None
            self.lost += seq.lost
        self._counter, self._at, self._count = counter, now, count
        self._objects = []
        return self._complete() if count == 0 else None

    def object(self, obj: RadarObject) -> list[RadarObject] | None:
        """One object frame of the open cycle: the whole cycle once its count is reached."""
        if self._objects is None:
            if not self._refused:  # a refused cycle's objects: its header was counted
                self._fault(CycleFault.ORPHAN if self._counter is None
                            else CycleFault.OVERFLOW)
            return None
        if obj.id in self._ids:
            self._fault(CycleFault.DUPLICATE)
            return None
        self._ids.add(obj.id)
        self._objects.append(obj)
        return self._complete() if len(self._objects) == self._count else None

    def _complete(self) -> list[RadarObject]:
        out = self._objects
        assert out is not None
        self._objects = None
        self.cycles += 1
        return out

    def _fault(self, code: CycleFault) -> None:
        self.faults[code] = self.faults.get(code, 0) + 1


@dataclass
class _Slot:
    generation: int
    seen: float
    obj: RadarObject | None  # None: the slot holds no valid track


@dataclass
class SlotTracker:
    """A slot radar's tracks. ``slots``: how many the radar has; ``timeout``: s after
    which a slot not heard from is empty."""

    slots: int
    timeout: float
    new_tracks: int = 0  # objects started (new-track bit or a slot turning valid)
    _slots: dict[int, _Slot] = field(default_factory=dict)

    def update(self, slot: int, valid: bool, new_track: bool, now: float,
               long_dist: float = 0.0, lat_dist: float = 0.0, rel_speed: float = 0.0,
               lat_speed: float = 0.0, motion: Motion = Motion.UNKNOWN) -> None:
        """One slot's frame (already checked: counter and checksum are the codec's)."""
        if not 0 <= slot < self.slots:
            raise ValueError(f"slot {slot} outside 0..{self.slots - 1}")
        s = self._slots.setdefault(slot, _Slot(0, now, None))
        if not valid:
            s.obj, s.seen = None, now
            return
        fresh = s.obj is None or now - s.seen > self.timeout
        if new_track or fresh:
            s.generation += 1
            self.new_tracks += 1
        s.seen = now
        s.obj = RadarObject(s.generation * self.slots + slot, long_dist, lat_dist, rel_speed,
                            lat_speed, motion)

    def objects(self, now: float) -> list[RadarObject]:
        """The valid tracks heard from within the timeout, by slot."""
        return [s.obj for _k, s in sorted(self._slots.items())
                if s.obj is not None and now - s.seen <= self.timeout]
