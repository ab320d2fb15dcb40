"""The fault catalogue: every scenario in ``config/scenarios/faults/`` on the bench, judged
against what it expects, and the table of what was measured.

For each fault the run is checked for: the vehicle's mode sequence from its first CACC on
(as the HIL read it from CACC_STATUS), the detection time (fault start to the first mode
change, or to the drive-by-wire's reaction) against the stated bound, the envelope (every
engaged setpoint within the acceleration limits and the jerk limit, the spacing never below
``min_spacing``, so no collision), standstill where the scenario demands it, and evidence
that the fault happened (frames touched, or the signal sent). Nothing in the table is
typed: ``cacc bench --faults`` writes it from the runs.
"""

from __future__ import annotations

import functools
import itertools
import json
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import IO

import can
import numpy as np

from cacc.config import OPEN_DECEL, VehicleConfig
from cacc.contract import Codec
from cacc.errors import FrameError
from cacc.faults import PROCESS_KINDS, UNSUPPORTED_KINDS, Fault
from cacc.scenario import Scenario, load_scenario, scenario_dir
from cacc.sim import simulate
from cacc.traffic import CLUTTER, RoadEvent, describe_clutter
from cacc_hil.bus.buses import native_vcan
from cacc_hil.hil_records import HilSummary, ModeChange, read_summary
from cacc_hil.platform import settle
from cacc_hil.platform.retry import until_valid
from cacc_hil.report import acceptance
from cacc_hil.report.judge import build_report, target_changes
from cacc_hil.report.parse import load_bench
from cacc_hil.report.record import BenchReport
from cacc_hil.run import DMA_LATENCY_DEFAULT, BenchRun, run_bench
from cacc_hil.world import dbw

# runs of a fault before a platform stall counts against it, as many as the end-to-end
# tests make (tests/benchruns.py). A shared host can freeze a quarter of the runs for a
# while; with p the share frozen, a catalogue of n faults fails by the machine alone with
# about n p^ATTEMPTS: 5 keeps that near one in sixty at p = 1/4, n = 22. Only a run that
# froze and did nothing else wrong is repeated (``report.machine_spoiled``).
ATTEMPTS = 5
JERK_SLACK = 0.0015  # m/s^2 per step: two DBC resolution steps of rounding
# s: a signal's instant (the bench's CLOCK_MONOTONIC) against its reaction's as the HIL
# dates it (a frame's arrival: the relay's wall stamp and the frame's age)
CLOCK_SKEW = 0.005
_JUDGING = threading.Lock()
# m/s of own speed below which a time gap is not measured: stopping, it grows without
# bound and says nothing (ISO 15622 states its time gaps for a vehicle under way)
TIME_GAP_MIN_SPEED = 1.0
BRAKING_BASE = "fault-base-braking"  # the braking- rows' platoon (config/scenarios/)
ROAD_BASE = "road-base"  # the cut- rows' platoon
# ISO 15622 (ACC): deceleration averaged over 2 s, and braking jerk averaged over 1 s, at
# most 5.0 / 4.0 / 2.5 m/s^3 at 0 / 5 / 20 m/s (interpolated between, held beyond)
ISO_AVERAGE = 2.0  # s
ISO_JERK_WINDOW = 1.0  # s
ISO_BRAKING_JERK = ((0.0, 5.0), (5.0, 4.0), (20.0, 2.5))  # (m/s, m/s^3)
ISO_STEP = 0.01  # s, the grid the setpoints are read on
ISO_SLACK = 0.01  # m/s^2 or share: DBC resolution and rounding


def catalogue_files() -> list[Path]:
    return sorted((scenario_dir() / "faults").glob("*.yaml"))


@dataclass
class Row:
    name: str
    fault: str
    expected: str
    reaction: str
    modes_expected: list[str]
    modes: list[str] = field(default_factory=list)
    bound_s: float | None = None
    detection_s: float | None = None
    min_spacing_m: float | None = None
    min_spacing_bound_m: float = 0.0
    min_time_gap_s: float | None = None  # spacing / own speed, above TIME_GAP_MIN_SPEED
    accel_range: tuple[float, float] | None = None  # engaged setpoints, m/s^2
    max_jerk: float | None = None  # m/s^3, engaged setpoints
    decel_2s: float | None = None  # m/s^2, the most negative 2-s average, engaged setpoints
    iso_jerk: float | None = None  # the largest 1-s braking jerk, a share of ISO's at speed
    envelope_held: bool = False
    stopped: bool | None = None
    evidence: str = ""
    problems: list[str] = field(default_factory=list)
    supported: bool = True
    wall_seconds: float = 0.0
    discarded_runs: int = 0

    @property
    def passed(self) -> bool:
        return self.supported and not self.problems


def _mode_sequence(changes: list[ModeChange], vehicle: int,
                   duration: float) -> list[tuple[float, str]]:
    """The vehicle's modes from its first CACC to the end of the scenario (not the bench's
    SIGTERM after it), repeats folded."""
    seq: list[tuple[float, str]] = []
    for m in changes:
        if m.vehicle != vehicle or m.t >= duration:
            continue
        if not seq and m.mode != "CACC":
            continue
        if not seq or seq[-1][1] != m.mode:
            seq.append((m.t, m.mode))
    return seq


def _setpoints(run: BenchRun, i: int, codec: Codec, k: float
               ) -> list[tuple[float, bool, float]]:
    """Follower i's setpoints as its recording holds them, (s, engaged, m/s^2): ours, or
    the car's request where its profile maps the setpoint, read as its drive-by-wire does."""
    wiring = run.wire(i)
    channel, sid = wiring.setpoint_frame(codec)
    read, _modulo = wiring.setpoint_reader(codec)
    log = run.capture(i, channel)
    out: list[tuple[float, bool, float]] = []
    if log is None:
        return out
    for msg in can.LogReader(str(log)):
        if msg.arbitration_id != sid:
            continue
        try:
            _counter, engaged, accel = read(sid, bytes(msg.data))
        except FrameError:  # a corrupted frame on the bus is no setpoint
            continue
        out.append((msg.timestamp / k, engaged, accel))
    return out


def envelope(sps: list[tuple[float, bool, float]], cfg: VehicleConfig
             ) -> tuple[tuple[float, float] | None, float | None, list[str]]:
    lim, ts = cfg.limits, cfg.ts
    engaged = [(t, a) for t, e, a in sps if e]
    if not engaged:
        return None, None, []
    accel = [a for _, a in engaged]
    problems = []
    lo, hi = min(accel), max(accel)
    if lo < lim.accel_min - 1e-9 or hi > lim.accel_max + 1e-9:
        problems.append(f"setpoint {lo:.3f}..{hi:.3f} m/s^2 outside "
                        f"[{lim.accel_min}, {lim.accel_max}]")
    jerk = 0.0
    for (t0, e0, a0), (t1, e1, a1) in itertools.pairwise(sps):
        if not (e0 and e1):
            continue
        ticks = max(1, round((t1 - t0) / ts))
        step = abs(a1 - a0)
        jerk = max(jerk, step / (ticks * ts))
        if step > lim.jerk_max * ts * ticks + JERK_SLACK:
            problems.append(f"setpoint step {step:.3f} m/s^2 in {ticks} tick(s) at t = "
                            f"{t1:.2f}: beyond {lim.jerk_max} m/s^3")
            break
    return (lo, hi), jerk, problems


def cause(sc: Scenario) -> Fault | RoadEvent:
    """What a catalogue row is about: its scenario's one fault, or its one road event (the
    first of its clutter)."""
    return sc.faults[0] if sc.faults else sc.road[0]


def one_cause(sc: Scenario) -> bool:
    """Whether a scenario is about one thing: a fault (among clutter, if any), a road
    event, or clutter alone."""
    if sc.faults:  # clutter may be its scene
        return len(sc.faults) == 1 and all(ev.kind in CLUTTER for ev in sc.road)
    return len(sc.road) == 1 or (bool(sc.road) and all(ev.kind in CLUTTER for ev in sc.road))


def what(sc: Scenario) -> str:
    """The row's cause in words: the fault or road event, or each piece of its clutter."""
    c = cause(sc)
    if isinstance(c, RoadEvent) and c.kind in CLUTTER:
        return describe_clutter(sc.road)
    return c.describe()


def evaluate(run: BenchRun, report: BenchReport, sc: Scenario) -> Row:
    assert sc.expect is not None
    ex = sc.expect
    fault = cause(sc)
    v = fault.vehicle
    hil = read_summary(run.out)
    row = Row(name=sc.name.removeprefix("fault-"), fault=what(sc), expected=ex.text,
              reaction=ex.reaction, modes_expected=list(ex.modes), bound_s=ex.within,
              min_spacing_bound_m=ex.min_spacing)
    bench = load_bench(run)
    if isinstance(fault, Fault):
        start = _actual_start(run, fault, hil, row)
    elif fault.kind in CLUTTER:
        start = _no_target_change(run, sc, row)
    else:
        start = _target_change(run, fault, row)
    seq = _mode_sequence(hil.mode_changes, v, sc.duration)
    before: list[str] = []  # reactions stamped before the fault began
    row.modes = [m for _, m in seq]
    if row.modes != list(ex.modes):
        row.problems.append(f"modes {row.modes}, expected {list(ex.modes)}")
    if ex.reaction == "mode":
        after = [t for t, _ in seq[1:] if t >= start - CLOCK_SKEW]
        row.detection_s = round(max(0.0, after[0] - start), 4) if after else None
    elif ex.reaction == "dbw":
        reactions = [(e.t, e.code) for e in hil.dbw_events if e.vehicle == v
                     and e.code in dbw.REACTIONS]
        ev = [t for t, _ in reactions if t >= start - CLOCK_SKEW]
        row.detection_s = round(max(0.0, ev[0] - start), 4) if ev else None
        before = [f"{c} at t = {t:.3f} s" for t, c in reactions if t < start - CLOCK_SKEW]
    if ex.reaction != "none":
        if row.detection_s is None:
            # a reaction stamped before its cause says the two clocks disagreed
            early = f" ({before[-1]}, before it)" if before else ""
            row.problems.append(f"no {ex.reaction} reaction after the fault{early}")
        elif ex.within is not None and row.detection_s > ex.within:
            row.problems.append(f"detected after {row.detection_s * 1000:.0f} ms, bound "
                                f"{ex.within * 1000:.0f} ms")
    else:
        fallbacks = [e for e in hil.dbw_events if e.code in dbw.FALLBACK_EVENTS]
        if fallbacks:
            row.problems.append(f"unexpected drive-by-wire fallback: {fallbacks[0]}")
    row.min_spacing_m = round(float(np.nanmin(bench.s[:, v])), 3)
    row.min_time_gap_s = min_time_gap(bench.s[:, v], bench.v[:, v])
    if not row.min_spacing_m >= ex.min_spacing:
        row.problems.append(f"spacing down to {row.min_spacing_m} m, bound {ex.min_spacing} m")
    cfg = sc.followers[v - 1].config
    sps = _setpoints(run, v - 1, Codec(), run.time_scale)
    row.accel_range, row.max_jerk, env = envelope(sps, cfg)
    row.problems += env
    row.decel_2s, row.iso_jerk, iso = iso_braking(sps, bench.t, bench.v[:, v])
    if ex.iso_braking:
        row.problems += iso
    row.envelope_held = not env and row.min_spacing_m >= ex.min_spacing
    final_v = float(bench.v[-1, v])
    row.stopped = final_v == 0.0
    if ex.stopped and not row.stopped:
        row.problems.append(f"not at standstill at the end ({final_v:.2f} m/s)")
    row.problems += bench_problems(report)
    return row


def iso_braking(sps: list[tuple[float, bool, float]], t: np.ndarray, v: np.ndarray
                ) -> tuple[float | None, float | None, list[str]]:
    """ISO 15622's braking of the engaged setpoints: the most negative 2-s average, and the
    largest jerk over 1 s against its limit at the speed (``ISO_BRAKING_JERK``), as a share
    of that limit; with what goes beyond either."""
    engaged = [(ti, a) for ti, e, a in sps if e]
    if len(engaged) < 2:
        return None, None, []
    ts = np.array([ti for ti, _ in engaged])
    acc = np.array([a for _, a in engaged])
    grid = np.arange(ts[0], ts[-1], ISO_STEP)
    a = np.interp(grid, ts, acc)
    per_2s, per_1s = round(ISO_AVERAGE / ISO_STEP), round(ISO_JERK_WINDOW / ISO_STEP)
    problems = []
    decel = float(np.min(np.convolve(a, np.ones(per_2s) / per_2s, mode="valid"))) \
        if len(a) >= per_2s else float(np.min(a))
    if decel < OPEN_DECEL - ISO_SLACK:
        problems.append(f"2-s average deceleration {decel:.2f} m/s^2, ISO 15622 "
                        f"{OPEN_DECEL} m/s^2")
    share = 0.0
    if len(a) > per_1s:
        jerk = (a[per_1s:] - a[:-per_1s]) / ISO_JERK_WINDOW  # braking jerk: a falling
        speed = np.interp(grid[:-per_1s], t, v)
        limit = np.interp(speed, [p[0] for p in ISO_BRAKING_JERK],
                          [p[1] for p in ISO_BRAKING_JERK])
        over = -jerk / limit
        share = max(0.0, float(np.max(over)))  # no braking at all: 0, not -0
        if share > 1.0 + ISO_SLACK:
            k = int(np.argmax(over))
            problems.append(f"braking jerk {-jerk[k]:.2f} m/s^3 at {speed[k]:.1f} m/s, ISO 15622 "
                            f"{limit[k]:.2f} m/s^3")
    return round(decel, 3), round(share, 3), problems


def min_time_gap(spacing: np.ndarray, speed: np.ndarray) -> float | None:
    """s: the smallest spacing over own speed while under way (TIME_GAP_MIN_SPEED)."""
    moving = speed >= TIME_GAP_MIN_SPEED
    if not moving.any():
        return None
    return round(float(np.nanmin(spacing[moving] / speed[moving])), 3)


def bench_problems(report: BenchReport) -> list[str]:
    """What the bench's timing did to a fault's run: a platform stall leaves it not
    comparable, an overload (the bench starved its daemons, or was starved) is its failure,
    whatever the fault did."""
    stall = [f"platform stall: {report.platform_stalls}"] if not report.valid else []
    return stall + acceptance.overloads(report)


def _target_change(run: BenchRun, ev: RoadEvent, row: Row) -> float:
    """When the vehicle's lane saw another target (the moving car's centre crossed into it,
    or the leader's out of it), from the in-lane target's IDs the world recorded: the
    detection time of a road event runs from there, not from the lane change's start."""
    changes = [c for c in target_changes(run) if c[1] == ev.vehicle]
    if not changes:
        row.problems.append("the vehicle's lane never saw another target")
        return ev.start
    t, _i, old, new = changes[0]
    row.evidence = f"in-lane target {old} → {new} at t = {t:.2f} s"
    return t


def _no_target_change(run: BenchRun, sc: Scenario, row: Row) -> float:
    """Clutter: the vehicle's lane keeps its target throughout (a problem if it changed)."""
    v = cause(sc).vehicle
    changes = [c for c in target_changes(run) if c[1] == v]
    if changes:
        t, _i, old, new = changes[0]
        row.problems.append(f"the lane's target changed {old} → {new} at t = {t:.2f} s")
    row.evidence = "the in-lane target never changed"
    return min(ev.start for ev in sc.road)


def _actual_start(run: BenchRun, fault: Fault, hil: HilSummary, row: Row) -> float:
    """When the fault really began, and the evidence that it did."""
    if fault.kind in PROCESS_KINDS:
        sent = [p for p in run.process_faults if p["kind"] == fault.kind]
        if not sent:
            row.problems.append(f"{fault.kind} was never sent")
            return fault.start
        row.evidence = f"{fault.kind} sent at t = {sent[0]['t']:.3f} s"
        return float(sent[0]["t"])  # type: ignore[arg-type]
    touched = sum(f.frames_touched for f in hil.faults)
    row.evidence = f"{touched} frames touched"
    if touched == 0:
        row.problems.append("the fault touched no frame")
    return fault.start


def run_catalogue(out: Path, only: list[str] | None = None, bus: str = "auto",
                  time_scale: float = 1.0, progress: IO[str] | None = None,
                  runner: Callable[..., BenchRun] = run_bench, jobs: int = 1,
                  dma_latency: int | None = DMA_LATENCY_DEFAULT) -> list[Row]:
    """One row per catalogue scenario, in file order. ``jobs`` runs that many faults at
    once on the bench's relay (each run brings up its own relay on its own port); on native
    vcan every run needs the same ``vcan1``, so they run one after the other."""
    scenarios = []
    for path in catalogue_files():
        sc = load_scenario(str(path))
        short = sc.name.removeprefix("fault-")
        if only and short not in only and sc.name not in only:
            continue
        if sc.expect is None or not one_cause(sc):
            raise ValueError(f"{path}: a catalogue scenario needs one fault (faults:), one "
                             "road event or only clutter (road:), and expect:")
        scenarios.append((path, sc))
    if bus in ("auto", "socketcan") and native_vcan(["vcan1"]):
        jobs = 1

    def one(item: tuple[Path, Scenario]) -> Row:
        return _run_fault(item[0], item[1], out, bus, time_scale, progress,
                          functools.partial(runner, dma_latency=dma_latency))

    if jobs <= 1:
        return [one(item) for item in scenarios]
    with ThreadPoolExecutor(max_workers=jobs) as pool:  # each worker waits on processes
        return list(pool.map(one, scenarios))


def _run_fault(path: Path, sc: Scenario, out: Path, bus: str, time_scale: float,
               progress: IO[str] | None, runner: Callable[..., BenchRun]) -> Row:
    """A fault's row: its scenario run again while the machine spoiled it (a platform
    stall and no overload, ``report.machine_spoiled``), at most ATTEMPTS times."""
    assert sc.expect is not None
    short = sc.name.removeprefix("fault-")
    fault = cause(sc)
    if isinstance(fault, Fault) and fault.kind in UNSUPPORTED_KINDS:
        return Row(name=short, fault=fault.describe(), expected=sc.expect.text,
                   reaction="none", modes_expected=list(sc.expect.modes),
                   supported=False, evidence=fault.reason or "")
    if progress is not None:
        progress.write(f"  {short}: {what(sc)}\n")
        progress.flush()

    def attempt(k: int) -> tuple[Row, bool]:
        run = runner(str(path), out / short / f"run{k}", progress=None, bus=bus,
                     time_scale=time_scale)
        with _JUDGING:  # pyplot's figures are global: one report at a time
            report = build_report(run)
            row = evaluate(run, report, sc)
        row.wall_seconds = round(run.wall_seconds, 1)
        return row, report.machine_spoiled

    (row, _spoiled), discarded = until_valid(
        attempt, lambda r: not r[1], ATTEMPTS, settle=settle.before_repeat(time_scale=time_scale))
    row.discarded_runs = len(discarded)
    return row


def _gap(x: float | None) -> str:
    return "–" if x is None else f"{x:.2f} s"


def _ms(x: float | None) -> str:
    return "–" if x is None else f"{x * 1000:.0f} ms"


def table(rows: list[Row]) -> str:
    lines = ["| fault | injected | expected reaction | modes (measured) | detection | bound | "
             "min spacing | min time gap | envelope | result |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        if not r.supported:
            lines.append(f"| {r.name} | {r.fault} | {r.expected} | – | – | – | – | – | – | "
                         f"not emulable: {r.evidence} |")
            continue
        env = "held" if r.envelope_held else "**broken**"
        if r.accel_range is not None and r.max_jerk is not None:
            env += (f" ({r.accel_range[0]:+.2f}..{r.accel_range[1]:+.2f} m/s², "
                    f"jerk ≤ {r.max_jerk:.1f} m/s³)")
        if r.decel_2s is not None and r.iso_jerk is not None:
            env += f"; 2-s average ≥ {r.decel_2s:+.2f} m/s², ISO jerk {r.iso_jerk:.0%}"
        result = "pass" if r.passed else "**FAIL**: " + "; ".join(r.problems)
        lines.append(f"| {r.name} | {r.fault} ({r.evidence}) | {r.expected} | "
                     f"{' → '.join(r.modes) or '–'} | {_ms(r.detection_s)} | {_ms(r.bound_s)} | "
                     f"{r.min_spacing_m:.2f} m | {_gap(r.min_time_gap_s)} | {env} | {result} |")
    return "\n".join(lines)


def undisturbed_min_spacing(scenario: str) -> float:
    """m: vehicle 1's smallest spacing in the offline simulation of ``scenario``."""
    return float(np.nanmin(simulate(load_scenario(scenario)).s[:, 1]))


def write(rows: list[Row], out: Path) -> str:
    out.mkdir(parents=True, exist_ok=True)
    text = table(rows)
    (out / "faults.json").write_text(json.dumps([asdict(r) | {"passed": r.passed}
                                                 for r in rows], indent=2) + "\n")
    passed = sum(r.passed for r in rows)
    supported = sum(r.supported for r in rows)
    head = (f"# Fault catalogue\n\n{passed} of {supported} emulable faults pass "
            f"({len(rows) - supported} not emulable on this bus). Generated by "
            "`cacc bench --faults`; each row is one run of a scenario in "
            "`config/scenarios/faults/`. The `braking-` rows run a fault again while it "
            "meets a closing gap: the leader brakes at -3.5 m/s² from 20 m/s to a stop as "
            f"the fault starts (`config/scenarios/{BRAKING_BASE}.yaml`; without a fault the "
            "follower's spacing "
            f"goes down to {undisturbed_min_spacing(BRAKING_BASE):.2f} m, `cacc simulate "
            f"--scenario {BRAKING_BASE}`). The `cut-` rows are traffic, not faults: a car "
            "cuts in ahead of the follower or the leader leaves the lane, at 20 m/s "
            f"(`config/scenarios/{ROAD_BASE}.yaml`); their spacing is to whatever is in the "
            "follower's lane. The `clutter` rows put cars in the next lane, standing objects "
            "beside and over the road and missed radar cycles around the follower: none may "
            "become its target. `sedan-` rows run on the sedan's own frames; `objects-` and "
            "`tracks-` rows on the sedan with an object radar, an ARS408-class list and 16 "
            "track slots, where the daemon picks the target itself (docs/traffic.md). "
            "Min time gap: spacing over own speed while "
            f"above {TIME_GAP_MIN_SPEED:g} m/s. The envelope gives the engaged setpoints' "
            "range and largest jerk, their most negative 2-s average and their largest 1-s "
            "braking jerk as a share of ISO 15622's limit at the speed (5.0 / 4.0 / 2.5 "
            "m/s³ at 0 / 5 / 20 m/s); the rows that demand ISO's braking say so.\n\n")
    (out / "faults.md").write_text(head + text + "\n")
    return head + text + "\n"
