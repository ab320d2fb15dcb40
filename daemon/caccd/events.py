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

import dataclasses
import types
import typing
from dataclasses import dataclass, field
from typing import Any, ClassVar

from cacc.errors import RecordError
from cacc.modes import Code
from cacc.records import Schema

from .logs import event, parse

LOG_SCHEMA = Schema("caccd-log", 1)


@dataclass(frozen=True)
class Running:
    """The tick loop started: the first line of a run's events."""

    EVENT: ClassVar[str] = "running"
    FORMATS: ClassVar[dict[str, str]] = {}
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
    FORMATS: ClassVar[dict[str, str]] = {}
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


@dataclass(frozen=True)
class Realtime:
    """A real-time setting and what the kernel said (``caccd.rt``); the HIL and the relay
    write the same line for their own memory lock."""

    EVENT: ClassVar[str] = "realtime"
    FORMATS: ClassVar[dict[str, str]] = {}
    setting: str  # SCHED_FIFO, cpu_affinity, cpu_dma_latency, gc_freeze, lock_memory
    result: str  # granted or refused
    details: dict[str, str] = field(default_factory=dict)  # priority, reason, hint, ...


Event = Running | ModeChanged | Overrun | TickSummary | Realtime
TYPES: dict[str, type[Any]] = {t.EVENT: t for t in typing.get_args(Event)}
OPEN = {TickSummary: "inputs", Realtime: "details"}  # the field that takes the other keys


def fields(ev: Event) -> dict[str, Any]:
    """The line's ``key=value`` fields of ``ev``, formatted as its type says."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(ev):
        value = getattr(ev, f.name)
        if f.name == OPEN.get(type(ev)):
            out.update(value)
        elif value is not None:
            spec = ev.FORMATS.get(f.name)
            out[f.name] = format(value, spec) if spec else value
    return out


def emit(level: int, ev: Event) -> None:
    event(level, ev.EVENT, **fields(ev))


def read(line: str, where: str = "a caccd log line") -> Event | None:
    """The typed event of one line; None for a line of an event without a type here."""
    kv = parse(line)
    cls = TYPES.get(kv.get("event", ""))
    if cls is None:
        return None
    kv = {k: v for k, v in kv.items() if k not in ("level", "event")}
    return typing.cast(Event, _build(cls, kv, f"{where}: event={cls.EVENT}"))


def check_schema(ev: Running, where: str) -> None:
    if ev.schema != str(LOG_SCHEMA):
        raise RecordError(f"{where}: log schema {ev.schema!r}, this reader knows "
                          f"{str(LOG_SCHEMA)!r}: read it with the version that wrote it")


def _build(cls: type[Any], kv: dict[str, str], where: str) -> Any:
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    open_field = OPEN.get(cls)
    known = {k: v for k, v in kv.items() if k in names and k != open_field}
    rest = {k: v for k, v in kv.items() if k not in known}
    missing = [f.name for f in dataclasses.fields(cls) if f.name not in known
               and f.name != open_field and f.default is dataclasses.MISSING]
    if missing or (rest and open_field is None):
        said = "; ".join(([f"missing {', '.join(missing)}"] if missing else [])
                         + ([f"unknown {', '.join(sorted(rest))}"]
                            if rest and open_field is None else []))
        raise RecordError(f"{where}: fields {said}: written by another version of caccd?")
    values = {k: _value(hints[k], v, f"{where}: {k}") for k, v in known.items()}
    if open_field is not None:
        values[open_field] = rest
    return cls(**values)


def _value(hint: Any, text: str, where: str) -> Any:
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        hint = next(a for a in typing.get_args(hint) if a is not type(None))
    try:
        if hint is Code:
            return Code(text)
        return hint(text) if hint in (int, float) else text
    except ValueError:
        raise RecordError(f"{where}: {text!r} is not a {hint.__name__}") from None


