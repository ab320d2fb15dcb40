"""``hil.json``: what the HIL process says of its run, as one typed record.

The HIL's shell (``cacc_hil.hil``) writes it; the report, the fault catalogue, the vcan
stage and the soak benchmark read it through ``read`` (``cacc.records``): a field renamed
on one side fails the other in one line instead of reading as absent.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from cacc.records import Schema, read

NAME = "hil.json"


@dataclass(frozen=True)
class SlotDeadline:
    """How the HIL kept its publication slots (ms where it says so)."""

    slots: int
    late_slots: int  # published more than cacc_hil.hil.LATE after their time
    late_fraction: float
    skipped_slots: int
    longest_skip: int
    wakes: int
    late: list[tuple[float, float]]  # the first late ones: (wall time of the wake-up, ms late)
    lateness_p50: float  # ms
    lateness_p99: float
    lateness_p999: float
    lateness_max: float
    compute_p50: float
    compute_p99: float
    compute_max: float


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
