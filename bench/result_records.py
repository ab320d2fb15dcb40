"""What each benchmark writes with ``--json`` and ``bench/run_all.py`` reads back: one record
type per benchmark, with its schema (``cacc.records``).

A result written by another version of a benchmark is refused in one line by the reader
(``make bench`` again), instead of a table that guesses at fields it does not find. A
figure that a machine may refuse to measure (a hold of /dev/cpu_dma_latency, SCHED_FIFO) is
optional in its type, and its row says so.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from cacc.records import Schema
from cacc_hil.hil_records import SlotDeadline


@dataclass(frozen=True)
class Spread:
    """Percentiles of one timing, in the unit its field names."""
    p50: float
    p99: float
    max: float


@dataclass(frozen=True)
class StepResult:
    """``bench/control_step.py``: the predictor step and the daemon's whole tick."""
    SCHEMA: ClassVar[Schema] = Schema("bench-control-step", 1)
    machine: str
    naive_eq8_us: float
    precomputed_dot_us: float
    control_step_us: float
    speedup_naive_over_precomputed: float
    # tick case (control_step.TICK_CASES) -> its compute time in us; a case the machine
    # refused (the cpu_dma_latency hold) is absent
    tick_us: dict[str, Spread]


@dataclass(frozen=True)
class WakeCase:
    """One case of ``bench/tick.py``: a wake-up mechanism under a load, with or without
    SCHED_FIFO. ``refused``: SCHED_FIFO was not granted, nothing measured."""
    mechanism: str  # "timerfd" or "asyncio.sleep"
    load: str  # "idle" or "2 busy"
    fifo: bool
    seconds: float
    refused: bool = False
    ticks: int = 0
    missed: int = 0
    late_ms: Spread | None = None
    late_p999_ms: float | None = None
    compute_us: Spread | None = None  # the daemon's real tick (timerfd only)


@dataclass(frozen=True)
class TickResult:
    SCHEMA: ClassVar[Schema] = Schema("bench-tick", 1)
    machine: str
    cases: list[WakeCase]


@dataclass(frozen=True)
class FootprintResult:
    """``bench/footprint.py``: one caccd at 100 Hz, and the floors under it."""
    SCHEMA: ClassVar[Schema] = Schema("bench-footprint", 1)
    machine: str
    bus: str
    seconds: float
    cpu_share_percent: float
    rss_first_mib: float
    rss_last_mib: float
    rss_growth_second_half_kib: float
    input_age_p50_ms: float
    input_age_p99_ms: float
    setpoint_latency_p50_ms: float
    setpoint_latency_p99_ms: float
    late_p99_ms: float
    overruns: int
    mode: str
    mode_codes: list[str]  # the daemon's mode-change codes (cacc.modes.Code names)
    cpu_dma_latency: int | None  # us held for the run, None: no hold (or refused)
    floor_timer_percent: float
    floor_percent: float
    floor_shell_percent: float | None  # None: not measured (--shell-seconds 0)


@dataclass(frozen=True)
class OfflineResult:
    """``bench/offline.py``: the simulator and the Fig. 2 sweep."""
    SCHEMA: ClassVar[Schema] = Schema("bench-offline", 1)
    machine: str
    simulator_paper5_wall_s: float
    simulator_paper5_times_real_time: float
    fig2_sweep_wall_s: float
    fig2_sweep_points_per_s: float
    fig2_sweep_python_control_wall_s: float
    fig2_sweep_speedup_vs_python_control: float
    fig2_sweep_max_abs_diff_printed_z_form: float
    fig2_sweep_max_abs_diff_s_form: float


@dataclass(frozen=True)
class ToolsResult:
    """``bench/tools.py``: the integrator's tools, seconds per shipped vehicle config."""
    SCHEMA: ClassVar[Schema] = Schema("bench-tools", 1)
    machine: str
    tune_s: dict[str, float]  # config stem -> seconds
    exact_analysis_s: dict[str, float]
    identify_60s_log_s: float

    @property
    def tune_max_s(self) -> float:
        return max(self.tune_s.values())

    @property
    def exact_analysis_max_s(self) -> float:
        return max(self.exact_analysis_s.values())


@dataclass(frozen=True)
class Discarded:
    """A run of one platoon size made again: the machine stalled in it."""
    missed_by_cause: dict[str, int]
    platform_stalls: int


@dataclass(frozen=True)
class ScaleRow:
    """One platoon size of ``bench/scale.py``, from the run that counted."""
    followers: int
    missed_ticks: int
    missed_by_cause: dict[str, int]  # cause (cacc_hil.platform.load) -> missed ticks
    hil_longest_skip: int
    worst_daemon_late_p99_ms: float
    hil_late_slots: int
    hil_slots: int
    hil_skipped_slots: int
    bench_cores: float
    cpu_percent_of_machine: float
    bus_load_percent: float
    left_cacc: bool
    platform_stalls: int
    overloads: int
    wall_s: float
    attempts: int = 1
    discarded: list[Discarded] = field(default_factory=list)


@dataclass(frozen=True)
class ScaleFailure:
    """The platoon size the bench could not run (the sizes after it were not tried)."""
    followers: int
    why: str


@dataclass(frozen=True)
class ScaleResult:
    SCHEMA: ClassVar[Schema] = Schema("bench-scale", 1)
    machine: str
    seconds: float
    rows: list[ScaleRow]
    failed: ScaleFailure | None = None


@dataclass(frozen=True)
class HeadroomRun:
    """One paper-5 bench run of ``bench/headroom.py``, from its report."""
    bus: str
    sched_fifo: int | None
    cpu_dma_latency: int | None
    cpu_dma_latency_note: str
    bench_cores: float
    cpu_seconds: dict[str, float]  # process -> CPU seconds in the scenario
    machine_busy: float | None
    steal: float | None  # share of the CPUs' time the host took; None: not measured
    hil_late_slots: int
    hil_slots: int
    hil_late_percent: float
    hil_late_in_freezes: int | None  # of them, late across a stop (None: no freeze probe)
    missed_ticks: int
    missed_ticks_frozen: int  # of them, missed in a platform stall
    machine_froze: bool
    overloads: int
    problems: list[str]
    valid: bool


@dataclass(frozen=True)
class WakeFloor:
    """A lone do-nothing SCHED_FIFO timerfd loop at the HIL's slot: wakes > 1 ms late."""
    wakes: int
    late: int
    sched_fifo: bool
    cpu_dma_latency: int | None

    @property
    def late_percent(self) -> float:
        return 100.0 * self.late / max(1, self.wakes)


@dataclass(frozen=True)
class HeadroomResult:
    SCHEMA: ClassVar[Schema] = Schema("bench-headroom", 1)
    machine: str
    idle: list[HeadroomRun]  # one per bus
    idle_unheld: HeadroomRun  # the relay run again without the cpu_dma_latency hold
    wake_floor: WakeFloor
    wake_floor_held: WakeFloor
    wake_floor_busy: WakeFloor  # beside the busy process
    busy: list[HeadroomRun]  # the runs that count
    busy_discarded: list[HeadroomRun]  # made again: the machine spoiled them

    def idle_on(self, bus: str) -> HeadroomRun | None:
        return next((r for r in self.idle if r.bus == bus), None)

    @property
    def every_busy(self) -> list[HeadroomRun]:
        """The HIL's lateness is judged over every busy run, the spoiled ones too."""
        return self.busy + self.busy_discarded

    @property
    def busy_valid(self) -> int:
        return sum(r.valid for r in self.busy)

    @property
    def busy_froze(self) -> int:
        return sum(r.machine_froze for r in self.busy)

    @property
    def busy_missed_ticks(self) -> int:
        return sum(r.missed_ticks for r in self.busy)

    @property
    def busy_missed_ticks_frozen(self) -> int:
        return sum(r.missed_ticks_frozen for r in self.busy)

    @property
    def busy_hil_late_slots(self) -> int:
        return sum(r.hil_late_slots for r in self.every_busy)

    @property
    def busy_hil_slots(self) -> int:
        return sum(r.hil_slots for r in self.every_busy)

    @property
    def busy_hil_late_in_freezes(self) -> int:
        return sum(r.hil_late_in_freezes or 0 for r in self.every_busy)

    @property
    def busy_steal(self) -> list[float]:
        return [r.steal for r in self.every_busy if r.steal is not None]


@dataclass(frozen=True)
class FuzzResult:
    """``bench/fuzz.py``: random frames into the daemon's inputs and tick."""
    SCHEMA: ClassVar[Schema] = Schema("bench-fuzz", 1)
    seconds: float
    seed: int
    inputs: int
    decoded: int
    rejected: dict[str, int]  # reason -> inputs
    ticks: int
    failures: int
    failure_examples: list[str]
    inputs_per_s: int


@dataclass(frozen=True)
class TableRow:
    figure: str
    measured: str
    target: str
    met: str  # "yes", "**no**" or "-" (no target)


@dataclass(frozen=True)
class BenchTable:
    """``bench/results/latest.json``: the table ``bench/run_all.py`` made."""
    SCHEMA: ClassVar[Schema] = Schema("bench-table", 1)
    machine: str
    took: str
    rows: list[TableRow]


@dataclass(frozen=True)
class SoakDaemon:
    """One daemon's missed ticks in a soak, by where they fell, and its wake lateness."""
    missed_injected: int  # inside an injected SIGSTOP
    missed_platform: int  # beside a platform stall of the machine
    missed_other: int  # the rest: must be zero
    late_p99_ms: float | None
    late_max_ms: float | None
    modes: list[str]


@dataclass(frozen=True)
class SoakMemory:
    """One process's resident set in kB: first sample, median after warm-up, last, growth."""
    first_kb: int | None
    after_warmup_kb: int | None
    last_kb: int | None
    growth_kb: int | None


@dataclass(frozen=True)
class SoakFrames:
    missing_from_recording: int
    dbw_setpoints_lost: int
    v2v_lost_by_radio: int


@dataclass(frozen=True)
class SoakResult:
    """``bench/soak.py``: the bench for minutes with faults sprinkled in."""
    SCHEMA: ClassVar[Schema] = Schema("bench-soak", 1)
    minutes: float
    faults: int
    platform_stall_times: list[float]  # s of scenario time
    hil_stall_events: int
    daemons: dict[str, SoakDaemon]
    memory: dict[str, SoakMemory]
    frames: dict[str, SoakFrames]
    hil_deadline: SlotDeadline
    wall_seconds: float


@dataclass(frozen=True)
class ProfileCase:
    """One profile's per-tick cost: its inputs read and its tick, in microseconds."""
    profile: str
    channels: int
    frames_in: float  # frames the daemon reads a tick, on average
    cycle_us: Spread  # the tick's frames handled, then the tick (sample, step, send)
    tick_us: Spread  # the tick alone


@dataclass(frozen=True)
class ProfileTickResult:
    """``bench/profile_tick.py``: a vehicle profile's per-tick cost beside the default's."""
    SCHEMA: ClassVar[Schema] = Schema("bench-profile-tick", 1)
    machine: str
    bus: str
    ticks: int
    rounds: int
    cases: list[ProfileCase]  # each profile's fastest round (by the cycle's median)
    cycle_ratio: float  # realistic / default, medians of the whole cycle
    tick_ratio: float


@dataclass(frozen=True)
class MonitorResult:
    """``bench/monitor_cost.py``: ``cacc bench --monitor``'s own CPU with four vehicles live, and
    a recording of that run replayed at 20x."""
    SCHEMA: ClassVar[Schema] = Schema("bench-monitor", 2)
    machine: str
    scenario: str
    vehicles: int
    run_valid: bool  # the monitored run passed the bench's own checks (no overload, no stall)
    scenario_seconds: float  # wall seconds the scenario ran
    live_seconds: float  # wall seconds the monitor read the bench's buses
    live_cpu_seconds: float  # the monitor's thread meanwhile: the buses, the view, the screen
    live_cpu_percent: float  # of one core while live: the target
    ui_cpu_seconds: float  # the monitor's thread over its whole life, its start-up too
    bench_process_cpu_seconds: float  # the whole bench process with it (report: monitor)
    replay_frames: int
    replay_log_seconds: float  # the recording's length
    replay_speed: float
    replay_wall_seconds: float  # reading the files, then the clock's start to the last frame
    replay_ui_start_seconds: float  # the UI's start-up between the two, left out of the above


@dataclass(frozen=True)
class ObjectRadarCase:
    """One case of ``bench/object_radar.py``: a radar input's cost per cycle."""
    case: str
    objects: int  # a cycle's objects (1: the single-target frame)
    frames: int  # the cycle's frames
    cycle_us: Spread  # its frames handled and one sample
    tick_share_p99_percent: float  # the p99 over the 10 ms tick


@dataclass(frozen=True)
class ObjectRadarResult:
    """``bench/object_radar.py``: an object radar's cycle beside the single-target frame."""
    SCHEMA: ClassVar[Schema] = Schema("bench-object-radar", 1)
    machine: str
    tick_us: float
    target_share_percent: float  # of the tick the largest list may take
    cases: list[ObjectRadarCase]
    met: bool
