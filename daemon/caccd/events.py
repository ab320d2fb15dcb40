"""The daemon's event lines that other processes read, as typed records.

The daemon writes each through its type (``emit``); the bench's report, its benchmarks and
anyone reading journald through ``read``, which parses a line once into the typed event,
its reason as a ``Code``. A line of a known event that lacks a field, or has one the type
does not know, fails in one line (``RecordError``) instead of reading as absent: a field
renamed in the daemon breaks its readers loudly. The ``running`` line names the schema of
the lines after it (``LOG_SCHEMA``); ``check_schema`` refuses another one.

Lines of other events (``ready``, ``stopping``, ``send_failed``, ...) are for people and
stay ``key=value`` text; ``read`` returns None for them.
"""

from __future__ import annotations

import typing
from dataclasses import dataclass, field
from typing import Any, ClassVar

from cacc.errors import RecordError
from cacc.modes import Code
from cacc.records import Schema

from .logs import event, read_record, record_fields

LOG_SCHEMA = Schema("caccd-log", 1)


@dataclass(frozen=True)
class Running:
    """The tick loop started: the first line of a run's events."""

    EVENT: ClassVar[str] = "running"
    vehicle: int
    ts: float  # s
    channel: str
    schema: str = str(LOG_SCHEMA)


@dataclass(frozen=True)
class ModeChanged:
    EVENT: ClassVar[str] = "mode"
    # wall time to line the event up with a candump log's timestamps; the tick's deadline
    # on CLOCK_MONOTONIC (due_mono), which puts the change on the bench's tick grid exactly
    FORMATS: ClassVar[dict[str, str]] = {"wall": ".3f", "due_mono": ".6f"}
    tick: int
    previous: str  # a cacc.modes.Mode name
    mode: str
    reason: str  # for people; code is for programs
    code: Code
    wall: float  # s, time.time()
    due_mono: float | None = None  # s, CLOCK_MONOTONIC; None before the timer was armed


@dataclass(frozen=True)
class TargetChanged:
    """The radar's target is another vehicle (a cut-in or cut-out), in whatever mode: in
    CACC the same tick's mode change says so too, in ACC it is the only line."""

    EVENT: ClassVar[str] = "target"
    FORMATS: ClassVar[dict[str, str]] = {"spacing": ".2f", "wall": ".3f"}
    tick: int
    previous: int  # the radar's target ID before, and now
    target: int
    spacing: float  # m, to the new target
    code: Code  # TARGET_CUT_IN or TARGET_CUT_OUT
    wall: float  # s, time.time()


@dataclass(frozen=True)
class Overrun:
    """Ticks missed at one wake-up."""

    EVENT: ClassVar[str] = "overrun"
    FORMATS: ClassVar[dict[str, str]] = {"wall": ".3f"}
    tick: int
    missed: int
    lateness_ms: float
    wall: float  # s, time.time()


@dataclass(frozen=True)
class TickSummary:
    """One window of ticks (``summary_period_ticks``); counters are since start."""

    EVENT: ClassVar[str] = "summary"
    tick: int
    mode: str
    late_p50_ms: float
    late_p99_ms: float
    late_max_ms: float
    compute_p99_ms: float
    overruns: int
    longest_stall: int
    sent: int
    send_failures: int
    v2v_filled: int
    major_faults: int
    input_age_p50_ms: float
    input_age_p99_ms: float
    setpoint_latency_p50_ms: float
    setpoint_latency_p99_ms: float
    # per input channel: "<name>_age_ms" (a number or "never") and "<name>_bad"
    inputs: dict[str, str] = field(default_factory=dict)
    OPEN: ClassVar[str] = "inputs"  # the field that takes the keys not named above


@dataclass(frozen=True)
class Realtime:
    """A real-time setting and what the kernel said (``caccd.rt``); the HIL and the relay
    write the same line for their own memory lock."""

    EVENT: ClassVar[str] = "realtime"
    setting: str  # SCHED_FIFO, cpu_affinity, cpu_dma_latency, gc_freeze, lock_memory
    result: str  # granted or refused
    details: dict[str, str] = field(default_factory=dict)  # priority, reason, hint, ...
    OPEN: ClassVar[str] = "details"

    @classmethod
    def of(cls, setting: str, result: str, **details: object) -> Realtime:
        return cls(setting, result, {k: str(v) for k, v in details.items()})


Event = Running | ModeChanged | TargetChanged | Overrun | TickSummary | Realtime
TYPES: dict[str, type[Any]] = {t.EVENT: t for t in typing.get_args(Event)}


def emit(level: int, ev: Event) -> None:
    event(level, ev.EVENT, **record_fields(ev))


def read(line: str, where: str = "a caccd log line") -> Event | None:
    """The typed event of one line; None for a line of an event without a type here."""
    return typing.cast(Event | None, read_record(line, TYPES, where))


def check_schema(ev: Running, where: str) -> None:
    if ev.schema != str(LOG_SCHEMA):
        raise RecordError(f"{where}: log schema {ev.schema!r}, this reader knows "
                          f"{str(LOG_SCHEMA)!r}: read it with the version that wrote it")


