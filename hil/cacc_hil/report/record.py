"""The bench report as a record: what ``judge.build_report`` writes to report.json, with
its schema (``cacc.records``), and hands every in-process consumer (``render``, the
acceptance checks, the suites, the benchmarks)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from cacc.records import Schema, to_doc


@dataclass(frozen=True)
class ChannelFrames:
    """What one channel's recording holds, against what was sent on it."""

    counts: dict[str, int]  # frame name -> frames recorded
    recorded: int
    sent: int  # by the HIL and the daemon, its shutdown frames included
    missing: int  # sent but not recorded


@dataclass
class BenchReport:
    """A bench run judged: metrics, agreement with the simulation, timing, frames, slips.
    Nested parts that are read as tables (metrics, per-daemon figures) stay mappings."""

    SCHEMA: ClassVar[Schema] = Schema("bench-report", 1)

    scenario: str
    interface: str
    sched_fifo: int | None
    cpu_dma_latency: int | None  # us held on /dev/cpu_dma_latency during the run, or None
    cpu_dma_latency_note: str  # "held", "off" or "refused (...)"
    time_scale: float
    wall_seconds: float
    metrics: dict[str, Any]
    simulation_metrics: dict[str, Any]
    agreement: list[dict[str, Any]]
    # per follower, the tick its daemon engaged at against the script's (``engagement``):
    # the simulation above engages each vehicle when its daemon did
    engagements: list[dict[str, Any]]
    hil: dict[str, Any]  # deadline, dbw_events, mode_changes
    setpoints: dict[str, dict[str, Any]]  # channel -> when its setpoints reached the bus
    daemons: dict[str, dict[str, Any]]  # channel -> daemon_log() and its missed ticks
    frames: dict[str, ChannelFrames]
    processes: list[dict[str, Any]]
    # process -> its lock_memory result as it logged it: granted, refused, None (none logged)
    memory_locked: dict[str, str | None]
    all_processes_exited: bool
    sd_notify: dict[str, dict[str, Any]]
    plots: list[str]
    no_plot: str | None  # why there is no figure
    started_wall: float | None
    load: dict[str, Any]
    hiccups: list[dict[str, Any]]
    # a frozen machine cannot be compared with the simulation: such a run is discarded;
    # a bench that starved its own daemons (or was starved) has failed
    platform_stalls: list[dict[str, Any]]
    overloads: list[dict[str, Any]]
    machine_freezes: list[dict[str, Any]] | None
    valid: bool  # no platform stall: the run compares with the simulation
    # a platform stall and nothing the bench did (``retry.run_spoiled``): the one kind of
    # run made again; one with a stall and an overload fails as it is
    machine_spoiled: bool

    def as_json(self) -> dict[str, Any]:
        """report.json: the schema first, then every field."""
        return to_doc(self)
