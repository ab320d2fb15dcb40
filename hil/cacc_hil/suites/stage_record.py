"""What the vcan stage writes to ``stage.json`` and its readers take back through the same
type: the guest writes it, the host finishes the captures it left and adds what the
emulator did (``suites.vm``), and the tests read it. Each scenario's part carries the bench
report's tables as they are (``cacc_hil.report.tables``)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import ClassVar

from cacc.metrics import RunMetrics
from cacc.records import Schema
from cacc_hil.notify import NotifySummary
from cacc_hil.platform.jitwatch import JitSummary
from cacc_hil.platform.pace import Pace
from cacc_hil.report.tables import Agreement, HilDeadline, ProcessExit, Slip


@dataclass(frozen=True)
class CaptureCheck:
    """One channel's candump capture decoded with the DBC line by line, and through the
    ``cantools decode`` command one line of each frame id and its newest setpoint."""
    lines: int
    undecoded: int
    undecoded_examples: list[str]
    frame_ids: int
    cantools_lines: int
    cantools_undecoded: int
    cantools_undecoded_examples: list[str]
    last_setpoint: str | None  # cantools' text of the newest setpoint
    last_setpoint_line: str | None  # its candump line


@dataclass(frozen=True)
class TickFigures:
    """A daemon's wake-up and compute figures (ms) from its log."""
    late_p50_ms: float | None
    late_p99_ms: float | None
    late_max_ms: float | None
    compute_p99_ms: float | None
    overruns: int | None


@dataclass(frozen=True)
class Phases:
    """Wall seconds of a run's parts, from its start: where an emulated machine's time goes."""
    daemons_ready: float | None
    hil_started: float | None
    run: float
    report: float
    checks: float


@dataclass(frozen=True)
class StageLoad:
    """The machine over the scenario: what its time scale left of the CPUs."""
    machine_busy: float | None
    bench_cores: float | None
    steal: float | None


@dataclass(frozen=True)
class ScenarioResult:
    """One scenario of the stage: the last run's checks (a run the bench could not finish,
    or whose checks raised, has only the first fields)."""
    scenario: str
    valid: bool
    machine_spoiled: bool
    problems: list[str]
    platform_stalls: list[Slip]
    overloads: list[Slip]
    wall_seconds: float
    time_scale: float
    duration: float
    # None: left to finish_captures (the VM's host); {}: nothing to check
    captures: dict[str, CaptureCheck] | None = field(default_factory=dict)
    metrics: RunMetrics | None = None
    agreement: list[Agreement] = field(default_factory=list)
    sd_notify: dict[str, NotifySummary] = field(default_factory=dict)
    tick: dict[str, TickFigures] = field(default_factory=dict)
    hil_deadline: HilDeadline | None = None
    dbw_setpoints_vehicle1: dict[str, int] = field(default_factory=dict)
    corrupted_frame: str = ""
    corrupted_on: str = "vcan1"  # the bus it was sent on
    processes: list[ProcessExit] = field(default_factory=list)
    decode_seconds: float | None = None
    captures_checked: str | None = None  # where, when not in the stage
    load: StageLoad | None = None
    capture_logs: dict[str, str] = field(default_factory=dict)  # channel -> path in the out dir
    attempt: int = 0
    phases_s: Phases | None = None
    discarded_runs: list[list[Slip]] = field(default_factory=list)  # their platform stalls
    pace: Pace | None = None  # the CPUs' rate before the run, and the scale it gave
    pace_after: Pace | None = None  # measured again after an overloaded run
    replaced: ScenarioResult | None = None  # the overloaded run this one was made again for
    profile: str | None = None  # the vehicle profile every follower ran on (None: the configs')

    def paced(self, pace: Pace | None, pace_after: Pace | None = None,
              replaced: ScenarioResult | None = None) -> ScenarioResult:
        """This result with the rates around it (``platform.pace.run_paced``)."""
        return dataclasses.replace(self, pace=pace, pace_after=pace_after, replaced=replaced)


@dataclass(frozen=True)
class RawSocketProbe:
    """A raw CAN socket opened, bound and sent on as nobody with every capability dropped
    (None: could not be tried here, and why)."""
    ok: bool | None
    why: str | None = None
    output: str | None = None


@dataclass(frozen=True)
class Emulator:
    """What the VM's emulator did meanwhile, as its host saw it (``suites.vm``)."""
    tb_size_mib: int
    code_cache: JitSummary
    host_files: list[str]  # the folders bound from the cached export, or "no record"


@dataclass(frozen=True)
class Stage:
    SCHEMA: ClassVar[Schema] = Schema("vcan-stage", 1)
    wall_seconds: float
    kernel: str
    time_scales: dict[str, float]
    short: bool
    raw_can_socket_without_capabilities: RawSocketProbe
    softirq_fifo: dict[str, int | None] | None  # ksoftirqd/N -> priority set (None: refused)
    scenarios: dict[str, ScenarioResult]
    emulator: Emulator | None = None
