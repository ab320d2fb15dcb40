"""What the HIL process tells the others, as typed records: ``hil.json`` (``HilSummary``)
and the event lines it prints while it runs (``Started``, ``Progress``, ``Stall``,
``Complete``, and ``caccd.events.Realtime`` for its memory lock).

The HIL's shell (``cacc_hil.hil``) writes them; the bench, the report, the clock map, the
fault catalogue, the vcan stage and the soak benchmark read them through ``read_summary``
and ``read_event`` (``cacc.records``, ``caccd.logs.read_record``): a field renamed on one
side fails the other in one line instead of reading as absent. Its other lines (waiting,
error) are for people.
"""

from __future__ import annotations

import typing
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, TypeVar

from cacc.records import Schema, read
from caccd.events import Realtime
from caccd.logs import line, read_record, record_fields

NAME = "hil.json"
E = TypeVar("E")


@dataclass(frozen=True)
class SlotFigures:
    """How the HIL kept its publication slots (ms where it says so)."""

    slots: int
    late_slots: int  # published more than cacc_hil.hil_timing.LATE after their time
    late_fraction: float
    skipped_slots: int
    longest_skip: int
    wakes: int
    lateness_p50: float  # ms
    lateness_p99: float
    lateness_p999: float
    lateness_max: float
    compute_p50: float
    compute_p99: float
    compute_max: float


@dataclass(frozen=True)
class SlotDeadline(SlotFigures):
    """The slots' figures in hil.json, with the times of the first late ones."""

    late: list[tuple[float, float]]  # (wall time of the wake-up, ms late)


@dataclass(frozen=True)
class PlantCounts:
    late_commands: int  # commands given for an instant the plant had already passed


@dataclass(frozen=True)
class ChannelCounts:
    """One follower's channel: frames the HIL sent and read, and what its ECUs made of them."""

    vehicle: int
    sent: int
    received: int
    undecodable: int
    send_errors: int
    v2v_in_submitted: int
    v2v_in_lost: int
    setpoints: dict[str, int]  # the drive-by-wire's counts: applied, crc, counter, lost, ...


@dataclass(frozen=True)
class DbwEvent:
    vehicle: int
    t: float  # s, scenario time
    code: str  # a cacc.modes.Code value
    event: str


@dataclass(frozen=True)
class ModeChange:
    t: float  # s, scenario time the HIL read the daemon's CACC_STATUS
    vehicle: int
    mode: str  # a cacc.modes.Mode name


@dataclass(frozen=True)
class FaultCount:
    fault: str
    kind: str
    vehicle: int
    start: float  # s
    duration: float  # s
    frames_touched: int


@dataclass(frozen=True)
class HilSummary:
    SCHEMA: ClassVar[Schema] = Schema("hil", 1)

    scenario: str
    complete: bool  # the scenario ran past its last tick
    duration: float  # s
    slot: float  # s between publication slots
    lead: float  # s a slot's frames go out before its instant
    deadline: SlotDeadline
    cpu_seconds_scenario: float
    plant: PlantCounts
    frames: list[ChannelCounts]
    dbw_events: list[DbwEvent]
    mode_changes: list[ModeChange]
    faults: list[FaultCount]


def read_summary(out: Path) -> HilSummary:
    return read(HilSummary, out / NAME)


# -- the event lines -------------------------------------------------------------------------


@dataclass(frozen=True)
class Started:
    """Scenario t = 0: the wall clock then (the report lines the recordings' stamps up with
    the tick grid through it) and CLOCK_MONOTONIC itself, read off no other clock (the
    bench times its process faults on it)."""

    EVENT: ClassVar[str] = "started"
    FORMATS: ClassVar[dict[str, str]] = {"wall": ".6f", "mono": ".6f"}
    wall: float  # s, time.time()
    mono: float  # s, CLOCK_MONOTONIC, unscaled


@dataclass(frozen=True)
class Progress:
    """A whole scenario second reached, with the wall clock then (``platform.clockmap``)."""

    EVENT: ClassVar[str] = "progress"
    FORMATS: ClassVar[dict[str, str]] = {"duration": "g", "wall": ".6f"}
    t: int  # s, scenario time
    duration: float  # s, the scenario's
    wall: float  # s, time.time()


@dataclass(frozen=True)
class Stall:
    """A wake-up more than cacc_hil.hil.STALL_REPORT late."""

    EVENT: ClassVar[str] = "stall"
    FORMATS: ClassVar[dict[str, str]] = {"t": ".3f", "ms": ".1f", "gc_ms": ".1f"}
    t: float  # s, scenario time
    ms: float  # how late
    slots: int  # skipped
    gc_ms: float  # collector pauses since the slot before


@dataclass(frozen=True)
class Complete:
    EVENT: ClassVar[str] = "complete"
    FORMATS: ClassVar[dict[str, str]] = {"t": ".2f"}
    t: float  # s, the scenario's duration


HilEvent = Started | Progress | Stall | Complete | Realtime
EVENTS: dict[str, type[Any]] = {t.EVENT: t for t in (Started, Progress, Stall, Complete,
                                                     Realtime)}


def event_line(ev: HilEvent) -> str:
    return line(event=ev.EVENT, **record_fields(ev))


def read_event(text: str, where: str = "a HIL event line") -> HilEvent | None:
    """The typed event of one of the HIL's lines; None for its other lines."""
    return typing.cast(HilEvent | None, read_record(text, EVENTS, where))


def events_of(lines: Iterable[str], kind: type[E]) -> list[E]:
    """The HIL's events of one kind, in order."""
    return [ev for ln in lines if isinstance(ev := read_event(ln), kind)]
