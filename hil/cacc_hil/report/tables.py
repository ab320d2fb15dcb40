"""The bench report's tables, each a record (``cacc.records``): what ``judge.build_report``
computes, report.json and stage.json carry, and ``render``, the acceptance checks, the
suites and the benchmarks read by attribute. A field renamed here fails every reader, and
an old report.json fails its reader in one line."""

from __future__ import annotations

from dataclasses import dataclass, field

from cacc_hil.hil_records import DbwEvent, ModeChange, SlotFigures


@dataclass(frozen=True)
class Agreement:
    """One follower's bench trajectories against the offline simulation's."""
    id: int
    spacing_max_abs_m: float
    speed_max_abs_mps: float
    accel_max_abs_mps2: float
    accel_worst_t: float  # s: when, and the input delay before it: the setpoints that led there
    input_delay_s: float


@dataclass(frozen=True)
class EngagementRow:
    """A follower's engagement against the script's (``report.engagement.Engagement``)."""
    vehicle: int
    tick: int | None
    expected: int
    frame_t: float | None
    latest: int
    ok: bool
    text: str


@dataclass(frozen=True)
class HilDeadline(SlotFigures):
    """The HIL's slot timing as the report keeps it (hil.json's ``SlotDeadline`` but the
    late slots' times, which stay there), and of the late slots how many the machine's
    freezes explain (None: no freeze probe)."""
    late_in_freezes: int | None


@dataclass(frozen=True)
class HilPart:
    """What the HIL says of the run (hil.json): its slots, the drive-by-wires' events and
    the mode changes it saw in the daemons' CACC_STATUS frames."""
    deadline: HilDeadline
    dbw_events: list[DbwEvent]
    mode_changes: list[ModeChange]


@dataclass(frozen=True)
class LateSetpoint:
    t: float  # scenario s
    ms: float  # after its tick
    cause: str  # cacc_hil.platform.load's cause

    def text(self) -> str:
        return f"t = {self.t:.2f} s {self.ms:.1f} ms ({self.cause})"


@dataclass(frozen=True)
class SetpointTiming:
    """One channel's setpoints against their ticks (``report.setpoints``)."""
    setpoints: int
    late_p50_ms: float | None
    late_p99_ms: float | None
    late_max_ms: float | None
    late_count: int
    late: list[LateSetpoint]  # the most late, at most setpoints.LISTED


@dataclass(frozen=True)
class DaemonMode:
    """A mode change as the daemon logged it (``caccd.events.ModeChanged``)."""
    tick: int
    previous: str
    to: str
    reason: str
    code: str  # cacc.modes.Code value
    wall: float | None
    due_mono: float | None


@dataclass(frozen=True)
class OverrunAt:
    wall: float
    missed: int


@dataclass(frozen=True)
class MissedTicks:
    """Ticks a daemon missed at once while the scenario ran, and whose doing it was."""
    t: float
    missed: int
    cause: str


@dataclass(frozen=True)
class DaemonLog:
    """What one daemon's log says (``report.parse.daemon_log``); None where it logged no
    summary. ``missed_*`` are judged against the scenario's span (``judge``)."""
    late_p50_ms: float | None
    late_p99_ms: float | None
    late_max_ms: float | None
    compute_p99_ms: float | None
    overruns: int | None
    longest_stall: int | None
    sent: int | None
    send_failures: int | None
    v2v_filled: int | None
    mode_changes: list[DaemonMode]
    overruns_at: list[OverrunAt]
    errors: list[str]
    lock_memory: str | None
    missed_ticks: list[MissedTicks] = field(default_factory=list)
    missed_in_scenario: int = 0
    missed_unexplained: int = 0  # of them, not in a platform stall


@dataclass(frozen=True)
class ProcessExit:
    name: str
    exit_code: int | None
    exit_seconds: float | None
    killed: bool


@dataclass(frozen=True)
class LoadSummary:
    """CPU per process and of the whole bench over the scenario, and the machine's load."""
    seconds: float
    cpu_seconds: dict[str, float]
    bench_cores: float
    machine_busy: float | None
    pressure: float | None
    steal: float | None
    major_faults: dict[str, int]  # process -> page faults read from disk


@dataclass(frozen=True)
class SlipLoad:
    """The machine around a slip (``platform.load.Window``)."""
    busy: float
    pressure: float | None
    bench_cores: float
    steal: float
    major_faults: int


@dataclass(frozen=True)
class Slip:
    """A moment the bench's timing slipped (``report.forensics``): what, when, how long
    (None: a timeout), whether it could time an input out, and whose doing it was."""
    source: str
    t: float
    ms: float | None
    severe: bool
    cause: str = ""
    load: SlipLoad | None = None


@dataclass(frozen=True)
class Freeze:
    """A stop of the freeze probe: scenario s, and how long."""
    t: float
    ms: float
