"""The bench report as a record: what ``judge.build_report`` writes to report.json, with
its schema (``cacc.records``), and hands every in-process consumer (``render``, the
acceptance checks, the suites, the benchmarks)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from cacc.metrics import RunMetrics
from cacc.records import Schema
from cacc_hil.notify import NotifySummary
from cacc_hil.report.tables import (
    Agreement,
    DaemonLog,
    EngagementRow,
    Freeze,
    HilPart,
    LoadSummary,
    ProcessExit,
    SetpointTiming,
    Slip,
)


@dataclass(frozen=True)
class ChannelFrames:
    """What one channel's recording holds, against what was sent on it."""

    counts: dict[str, int]  # frame name -> frames recorded
    recorded: int
    sent: int  # by the HIL and the daemon, its shutdown frames included
    missing: int  # sent but not recorded


@dataclass
class BenchReport:
    """A bench run judged: metrics, agreement with the simulation, timing, frames, slips;
    every table a record of its own (``cacc_hil.report.tables``)."""

    SCHEMA: ClassVar[Schema] = Schema("bench-report", 2)

    scenario: str
    interface: str
    sched_fifo: int | None
    cpu_dma_latency: int | None  # us held on /dev/cpu_dma_latency during the run, or None
    cpu_dma_latency_note: str  # "held", "off" or "refused (...)"
    time_scale: float
    wall_seconds: float
    metrics: RunMetrics
    simulation_metrics: RunMetrics
    agreement: list[Agreement]
    # per follower, the tick its daemon engaged at against the script's (``engagement``):
    # the simulation above engages each vehicle when its daemon did
    engagements: list[EngagementRow]
    hil: HilPart
    setpoints: dict[str, SetpointTiming]  # channel -> when its setpoints reached the bus
    daemons: dict[str, DaemonLog]  # channel -> its log, and its missed ticks
    frames: dict[str, ChannelFrames]
    processes: list[ProcessExit]
    # process -> its lock_memory result as it logged it: granted, refused, None (none logged)
    memory_locked: dict[str, str | None]
    all_processes_exited: bool
    sd_notify: dict[str, NotifySummary]
    plots: list[str]
    no_plot: str | None  # why there is no figure
    started_wall: float | None
    load: LoadSummary | None  # None: the run never started, or no load was sampled
    hiccups: list[Slip]
    # a frozen machine cannot be compared with the simulation: such a run is discarded;
    # a bench that starved its own daemons (or was starved) has failed
    platform_stalls: list[Slip]
    overloads: list[Slip]
    machine_freezes: list[Freeze] | None
    valid: bool  # no platform stall: the run compares with the simulation
    # a platform stall and nothing the bench did (``retry.run_spoiled``): the one kind of
    # run made again; one with a stall and an overload fails as it is
    machine_spoiled: bool
