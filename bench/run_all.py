"""Run every benchmark, print one table against the targets, write JSON and BENCHMARKS.md.

    python bench/run_all.py        (make bench)

Each figure is measured against its baseline in the same run; the machine is described at
the top of the table, and each target says whether it is met. Takes about 20 minutes on
two cores.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

from result_records import (
    BenchTable,
    FootprintResult,
    HeadroomResult,
    HeadroomRun,
    MonitorResult,
    ObjectRadarResult,
    OfflineResult,
    ProfileTickResult,
    ScaleResult,
    ScaleRow,
    Spread,
    StepResult,
    TableRow,
    TickResult,
    ToolsResult,
    WakeFloor,
)
from scale import table as scale_table

from cacc import records
from cacc.errors import RecordError
from cacc.records import Record

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results"
TABLE_ONLY = "--table-only" in sys.argv  # rebuild the table from bench/results/*.json
R = TypeVar("R", bound=Record)


def run(cls: type[R], script: str, *args: str, tag: str = "") -> R:
    """One benchmark's result, run now (or read back with --table-only): a result of
    another version of the benchmark is refused in one line (run ``make bench``)."""
    RESULTS.mkdir(exist_ok=True)
    out = RESULTS / f"{Path(script).stem}{tag}.json"
    if not TABLE_ONLY:
        print(f"== {script} {' '.join(args)}", flush=True)
        subprocess.run([sys.executable, str(HERE / script), *args, "--json", str(out)],
                       check=True)
    return records.read(cls, out)


def cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


Row = tuple[str, str, str]  # figure, measured, target


@dataclass(frozen=True)
class Results:
    """Every benchmark's result of one run of the table."""
    step: StepResult
    tick: TickResult
    foot: FootprintResult  # relay bus, 60 s
    foot_tcp: FootprintResult
    foot_remote: FootprintResult
    foot_held: FootprintResult  # the idle states held as cacc bench holds them
    off: OfflineResult
    tools: ToolsResult
    scale: ScaleResult
    head: HeadroomResult
    profiles: ProfileTickResult
    monitor: MonitorResult
    objects: ObjectRadarResult


def main() -> int:
    t0 = time.monotonic()
    try:
        res = measure()
    except RecordError as err:
        print(f"bench/run_all.py: {err}", file=sys.stderr)
        return 1
    rows = (step_rows(res.step) + profile_rows(res.profiles) + wakeup_rows(res.tick)
            + headroom_rows(res.head, res.foot, res.foot_remote, res.scale,
                            zero_miss_sizes(res.scale), res.foot_tcp, res.foot_held)
            + daemon_rows(res.foot, res.foot_remote) + offline_rows(res.off)
            + tool_rows(res.tools) + monitor_rows(res.monitor) + object_rows(res.objects))
    took = (previous_took() if TABLE_ONLY
            else f" in {(time.monotonic() - t0) / 60:.1f} minutes")
    write(rows, res.scale, took)
    return 0


def previous_took() -> str:
    """How long the run that measured bench/results/ took, as its table said (a rebuilt
    table keeps it)."""
    latest = RESULTS / "latest.json"
    return records.read(BenchTable, latest).took if latest.exists() else ""


def measure() -> Results:
    """Every benchmark's result (run now, or read back with --table-only)."""
    return Results(
        step=run(StepResult, "control_step.py"), tick=run(TickResult, "tick.py"),
        foot=run(FootprintResult, "footprint.py", "--seconds", "60"),
        foot_tcp=run(FootprintResult, "footprint.py", "--seconds", "30", "--bus",
                     "relay-tcp", "--shell-seconds", "0", tag="-tcp"),
        foot_remote=run(FootprintResult, "footprint.py", "--seconds", "30", "--bus",
                        "remote", tag="-remote"),
        foot_held=run(FootprintResult, "footprint.py", "--seconds", "30",
                      "--cpu-dma-latency", "0", tag="-held"),
        off=run(OfflineResult, "offline.py"), tools=run(ToolsResult, "tools.py"),
        scale=run(ScaleResult, "scale.py", "--sizes", "1,2,4,6,8,10,12", "--seconds", "15"),
        head=run(HeadroomResult, "headroom.py", "--busy-runs", "10"),
        profiles=run(ProfileTickResult, "profile_tick.py"),
        monitor=run(MonitorResult, "monitor_cost.py"),
        objects=run(ObjectRadarResult, "object_radar.py"),
    )


def first_bad(scale: ScaleResult) -> ScaleRow | None:
    """The scale row of the first platoon size that missed a tick, if any."""
    return next((r for r in scale.rows if r.missed_ticks), None)


def zero_miss_sizes(scale: ScaleResult) -> list[int]:
    """The platoon sizes below the first one that missed a tick or failed."""
    bad = first_bad(scale)
    return [r.followers for r in scale.rows if bad is None or r.followers < bad.followers]


def first_miss(scale: ScaleResult) -> str:
    """What the first size that missed a tick saw (or the size that failed): the machine
    freezing counts too (the target is zero), but the reader is told."""
    bad = first_bad(scale)
    if bad is None:
        return ("" if scale.failed is None
                else f"; {scale.failed.followers} failed: {scale.failed.why}")
    froze = (f", {bad.platform_stalls} platform stalls (the machine stalled in each of "
             f"{bad.attempts} runs)") if bad.platform_stalls else ""
    causes = bad.missed_by_cause
    why = (" (" + ", ".join(f"{c}: {m}" for c, m in sorted(causes.items())) + ")"
           if causes else "")
    return f"; {bad.followers}: {bad.missed_ticks} missed ticks{why}{froze}"


# the mode changes of a footprint run that stayed in CACC to the end (cacc.modes.Code values;
# the SIGTERM at the end logs no mode change)
STAYED_IN_CACC = ["INPUTS_VALID", "DRIVER_ENGAGE"]


def left_cacc(*runs: FootprintResult) -> str:
    """The footprint runs whose daemon did not go straight to CACC and stay there, with
    their mode-change codes: such a run measured a daemon in another mode for a while."""
    left = [f"{r.bus}: {', '.join(r.mode_codes)}" for r in runs
            if r.mode_codes != STAYED_IN_CACC]
    return f"; not in CACC throughout ({'; '.join(left)})" if left else ""


def discarded_runs(scale: ScaleResult) -> str:
    """The runs scale.py ran again for a platform stall, and what they missed."""
    gone = [(r.followers, d) for r in scale.rows for d in r.discarded]
    if not gone:
        return ""
    what = ", ".join(f"{n}: {sum(d.missed_by_cause.values())} missed" for n, d in gone)
    return f"; {len(gone)} run(s) discarded, the machine stalled in them ({what})"


def spread(sp: Spread, unit: str) -> str:
    """p50 / p99 / max, whole numbers."""
    return " / ".join(f"{x:.0f}" for x in (sp.p50, sp.p99, sp.max)) + f" {unit}"


def step_rows(step: StepResult) -> list[Row]:
    """The predictor step and the whole tick; the tick sending on python-can's virtual bus,
    then on the bench relay's socket, each judged against the same p99 target."""
    t = step.tick_us
    rows = [
        judged("Predictor step: naive eq. (8) / precomputed gains",
               f"{step.speedup_naive_over_precomputed:.0f}x", ">= 100x",
               step.speedup_naive_over_precomputed >= 100),
        ("Gain dot products alone", f"{step.precomputed_dot_us:.1f} us", "a few us"),
        judged("Whole tick, 100 Hz, p50 / p99 / max", spread(t["100hz"], "us"),
               "p99 < 200 us", t["100hz"].p99 < 200),
    ]
    if "100hz_dma0" in t:  # the hold is refused on some machines
        rows.append(judged("Whole tick, 100 Hz, cpu_dma_latency = 0",
                           spread(t["100hz_dma0"], "us"), "p99 < 200 us",
                           t["100hz_dma0"].p99 < 200))
    rows.append(judged("Whole tick, back to back", spread(t["back_to_back"], "us"),
                       "p99 < 200 us", t["back_to_back"].p99 < 200))
    for label, key in (("100 Hz", "relay_100hz"), ("back to back", "relay_back_to_back")):
        rows.append(judged(f"  same, {label}, sending on the bench relay's socket "
                           "(as caccd in cacc bench)", spread(t[key], "us"),
                           "p99 < 200 us", t[key].p99 < 200))
    return rows


def profile_rows(p: ProfileTickResult) -> list[Row]:
    """The realistic vehicle profile's per-tick cost against the default's, same run."""
    d, s = p.cases
    return [
        judged(f"Per-tick cost, {s.profile} profile / {d.profile} (frames in + tick, p50)",
               f"{p.cycle_ratio:.2f} ({s.cycle_us.p50:.0f} / {d.cycle_us.p50:.0f} us; "
               f"{s.channels} channels, {s.frames_in:g} frames a tick / {d.channels}, "
               f"{d.frames_in:g})", "<= 1.20", p.cycle_ratio <= 1.2),
        ("  the tick alone (sample, step, encode, send)",
         f"{p.tick_ratio:.2f} ({s.tick_us.p50:.0f} / {d.tick_us.p50:.0f} us)", "-"),
    ]


def monitor_rows(m: MonitorResult) -> list[Row]:
    """``cacc bench --monitor``'s own CPU live, and a replay of that run's recordings."""
    return [
        judged(f"Monitor's CPU, {m.vehicles} vehicles live ({m.scenario}, cacc bench "
               "--monitor)", f"{m.live_cpu_percent:.2f} % of a core ({m.live_cpu_seconds:.2f} s "
               f"over {m.live_seconds:.1f} s live; {m.ui_cpu_seconds:.2f} s with its start-up; "
               f"the bench process with it {m.bench_process_cpu_seconds:.2f} s); run valid: "
               f"{m.run_valid}", "<= 5 %, a valid run", m.live_cpu_percent <= 5.0 and m.run_valid),
        judged(f"Monitor replay, {m.replay_log_seconds:.0f} s of {m.vehicles} channels at "
               f"{m.replay_speed:g}x", f"{m.replay_wall_seconds:.2f} s wall: the files, then the "
               f"clock ({m.replay_frames} frames; the UI's start-up "
               f"{m.replay_ui_start_seconds:.2f} s beside it)", "< 2 s plus rendering",
               m.replay_wall_seconds < 2.0),
    ]


def object_rows(o: ObjectRadarResult) -> list[Row]:
    """An object radar's cycle (the daemon's input and sample) beside the single target."""
    single = next(c for c in o.cases if c.case.startswith("single"))
    big = max(o.cases, key=lambda c: c.objects)
    lists = ", ".join(f"{c.objects}: {c.cycle_us.p50:.0f} / {c.cycle_us.p99:.0f} us"
                      for c in o.cases if c is not single)
    return [judged(f"Object radar cycle, {big.objects} objects, p50/p99 (bench/object_radar.py)",
                   f"{big.cycle_us.p50:.0f} / {big.cycle_us.p99:.0f} us, "
                   f"{big.tick_share_p99_percent:.1f} % of the tick at p99 (single target "
                   f"{single.cycle_us.p50:.0f} / {single.cycle_us.p99:.0f} us; lists of {lists})",
                   f"<= {o.target_share_percent:.0f} % of the "
                   f"{o.tick_us / 1000:g} ms tick", o.met)]


def wakeup_rows(tick: TickResult) -> list[Row]:
    fifo_busy = [c for c in tick.cases if c.fifo and not c.refused and c.load == "2 busy"]
    tfd = next((c for c in fifo_busy if c.mechanism == "timerfd"), None)
    sleep = next((c for c in fifo_busy if c.mechanism == "asyncio.sleep"), None)
    if not (tfd and sleep and tfd.late_ms and sleep.late_ms):
        return []  # SCHED_FIFO refused here: the target case was not measured
    return [
        judged("Wake lateness, timerfd, SCHED_FIFO + 2 busy, p50/p99/p99.9/max",
               f"{tfd.late_ms.p50:.3f} / {tfd.late_ms.p99:.3f} / "
               f"{tfd.late_p999_ms:.3f} / {tfd.late_ms.max:.2f} ms, "
               f"{tfd.missed} missed in {tfd.ticks}",
               "p99 <= 0.3, p99.9 <= 1 ms, 0 missed",
               tfd.late_ms.p99 <= 0.3 and (tfd.late_p999_ms or 0) <= 1.0 and tfd.missed == 0),
        ("  same, plain asyncio.sleep loop",
         f"{sleep.late_ms.p50:.3f} / {sleep.late_ms.p99:.3f} / "
         f"{sleep.late_p999_ms:.3f} / {sleep.late_ms.max:.2f} ms, "
         f"{sleep.missed} missed", "baseline"),
    ]


def daemon_rows(foot: FootprintResult, foot_remote: FootprintResult) -> list[Row]:
    return [
        ("Daemon CPU share of one core at 100 Hz (python-can-remote bus)",
         f"{foot_remote.cpu_share_percent:.1f} %", "baseline"),
        ("  floor: a loop woken as often (100 Hz timerfd + a datagram a cycle), no work",
         f"{foot.floor_percent:.1f} % (timerfd alone: {foot.floor_timer_percent:.1f} %)",
         "baseline"),
        *([("  floor: the daemon's shell and python-can on the relay, same frames in and "
            "out, no decode/tick/encode", f"{foot.floor_shell_percent:.1f} %", "baseline")]
          if foot.floor_shell_percent is not None else []),
        # judged on the second half: a leak grows in both halves, memory a path touches
        # only the first time it runs (warm-up) in the first only
        judged("Daemon RSS, start -> end of 60 s", f"{foot.rss_first_mib:.1f} -> "
               f"{foot.rss_last_mib:.1f} MiB, "
               f"{foot.rss_growth_second_half_kib:+.0f} KiB over the second half",
               "no growth in the second half", foot.rss_growth_second_half_kib <= 0),
        ("Input age: radar frame -> tick using it (sent 2 ms before the tick), p50 / p99",
         f"{foot.input_age_p50_ms:.2f} / {foot.input_age_p99_ms:.2f} ms", "-"),
        ("Tick wake-up -> setpoint handed to the bus, p50 / p99",
         f"{foot.setpoint_latency_p50_ms:.2f} / {foot.setpoint_latency_p99_ms:.2f} ms",
         "-"),
    ]


def offline_rows(off: OfflineResult) -> list[Row]:
    return [
        judged("Simulator, paper-5",
               f"{off.simulator_paper5_times_real_time:.0f}x real time", ">= 200x",
               off.simulator_paper5_times_real_time >= 200),
        judged("Fig. 2 sweep vs python-control",
               f"{off.fig2_sweep_speedup_vs_python_control:.0f}x"
               f" faster ({off.fig2_sweep_wall_s:.2f} s vs "
               f"{off.fig2_sweep_python_control_wall_s:.1f} s)", ">= 50x",
               off.fig2_sweep_speedup_vs_python_control >= 50),
        judged("  agreement (s-form / printed z-form)",
               f"{off.fig2_sweep_max_abs_diff_s_form:.1e} / "
               f"{off.fig2_sweep_max_abs_diff_printed_z_form:.1e}", "1e-9",
               off.fig2_sweep_max_abs_diff_s_form <= 1e-9),
    ]


def tool_rows(tools: ToolsResult) -> list[Row]:
    return [
        judged("cacc tune, slowest shipped vehicle (3600 gain sets)",
               f"{tools.tune_max_s:.1f} s", "<= 5 s", tools.tune_max_s <= 5.0),
        judged("Exact analysis (the daemon's gate), slowest shipped vehicle",
               f"{tools.exact_analysis_max_s * 1000:.0f} ms", "<= 500 ms",
               tools.exact_analysis_max_s <= 0.5),
        judged("cacc identify, 60 s log", f"{tools.identify_60s_log_s:.1f} s", "<= 5 s",
               tools.identify_60s_log_s <= 5.0),
    ]


def write(rows: list[Row], scale: ScaleResult, took: str) -> None:
    """The table on stdout, in BENCHMARKS.md and in bench/results/latest.json."""
    machine = (f"{cpu_model()}, {os.cpu_count()} cores, {platform.system()} "
               f"{platform.release()}, Python {platform.python_version()}")
    table = [TableRow(n.strip(), v, t, met(n)) for n, v, t in rows]
    width = max(len(r[0]) for r in rows)
    print(f"\nmachine: {machine}\n")
    for (name, value, target), row in zip(rows, table, strict=True):
        print(f"{name:<{width}}  {value:<48}  target: {target}  {row.met}")
    lines = ["# Benchmarks", "", f"Produced by `make bench` (`python bench/run_all.py`){took} "
             f"on: {machine}.", "",
             "| figure | measured | target | met |", "| --- | --- | --- | --- |"]
    lines += [f"| {r.figure} | {r.measured} | {r.target} | {r.met} |" for r in table]
    lines += ["", "Per-benchmark JSON is in `bench/results/` (not committed). The scale "
              f"table (`python bench/scale.py`, {scale.seconds:g} s runs):", "", "```"]
    lines += [*scale_table(scale), "```", ""]
    (ROOT / "BENCHMARKS.md").write_text("\n".join(lines))
    records.write(BenchTable(machine, took, table), RESULTS / "latest.json")


JUDGED: dict[str, bool] = {}  # figure -> whether its target is met, filled as rows are made


def met(name: str) -> str:
    """A row's verdict, judged where the figure was made; "-" for a figure with no target."""
    if name in JUDGED:
        return "yes" if JUDGED[name] else "**no**"
    return "-"


def judged(name: str, value: str, target: str, ok: bool) -> Row:
    JUDGED[name] = ok
    return name, value, target


def held(r: HeadroomRun | WakeFloor | FootprintResult) -> str:
    """How a run or the floor left the CPUs' idle states."""
    us = r.cpu_dma_latency
    return f"cpu_dma_latency {us} us held" if us is not None else "no cpu_dma_latency hold"


def wake_floor_row(head: HeadroomResult) -> list[Row]:
    """The floor under the HIL's lateness, in the same run."""
    rows = []
    for floor, where in ((head.wake_floor, ""), (head.wake_floor_held, ""),
                         (head.wake_floor_busy, ", beside the busy process")):
        rows.append(("  floor: a lone SCHED_FIFO timerfd loop at 100 Hz, no work, wakes > 1 "
                     f"ms late{where} ({held(floor)})",
                     f"{floor.late} of {floor.wakes} ({floor.late_percent:.2f} %)"
                     + ("" if floor.sched_fifo else ", SCHED_FIFO refused"), "baseline"))
    return rows


def held_row(head: HeadroomResult) -> list[Row]:
    """The idle run again the other way round, for comparison: without the cpu_dma_latency
    hold."""
    r = head.idle_unheld
    how = "no cpu_dma_latency hold (cacc bench --cpu-dma-latency off)"
    return [(f"  the idle run again, {how}",
             f"{r.hil_late_slots} of {r.hil_slots} ({r.hil_late_percent:.2f} %)"
             + in_freezes(r.hil_late_in_freezes)
             + f"; bench CPU {r.bench_cores:.2f} cores", "baseline")]


def in_freezes(n: int | None) -> str:
    """How many of the late slots came across a stop of the freeze probe (not counted off:
    the target is judged on every late slot)."""
    return "" if not n else f", {n} of them across a machine freeze"


CALM_STEAL = 0.01  # share of the CPUs' time: a run the host took less than this from


def calm_busy_row(head: HeadroomResult) -> list[Row]:
    """The busy runs' late slots once more, over only the runs the host stole less than
    CALM_STEAL of the CPUs' time from: what the bench does beside a busy process when the
    host leaves the guest alone. A baseline beside the judged row, which counts every run;
    no row where no run measured the host's steal."""
    runs = [r for r in head.every_busy if r.steal is not None]
    if not runs:
        return []
    calm = [r for r in runs if r.steal is not None and r.steal < CALM_STEAL]
    late, slots = sum(r.hil_late_slots for r in calm), sum(r.hil_slots for r in calm)
    text = (f"{late} of {slots} ({100.0 * late / slots:.2f} %) in {len(calm)} of "
            f"{len(runs)} runs" if calm else f"none of the {len(runs)} runs")
    return [(f"  same, only the busy runs the host stole < {100 * CALM_STEAL:.0f} % of the "
             "CPUs from", text, "baseline")]


def stolen(steal: list[float], idle: float | None) -> str:
    """The share of the CPUs the host took in each busy run (``steal``) and in the idle run
    on the relay (``idle``), beside the busy runs' late slots (context, not counted off: the
    target is judged on every late slot)."""
    if not steal:
        return ""
    # whole percents, or tenths where every run lost under 1 % (else "0-0 %")
    digits = 0 if max(steal) >= 0.01 else 1
    low, high = (f"{100 * x:.{digits}f}" for x in (min(steal), max(steal)))
    span = f"{low}-{high} % of the CPUs in those runs" if low != high else \
        f"{low} % of the CPUs in each of those runs"
    return (f"; the host stole {span} (mean {100 * sum(steal) / len(steal):.1f} %"
            + (f", the idle run {100 * idle:.1f} %)" if idle is not None else ")"))


def busy_discarded(head: HeadroomResult) -> str:
    """The busy runs made again for a platform stall."""
    gone = head.busy_discarded
    if not gone:
        return ""
    return (f"; {len(gone)} run(s) made again, the machine stalled in them "
            f"({sum(r.missed_ticks for r in gone)} ticks missed there, all in a platform "
            "stall, no overload)")


def daemon_held_row(foot: FootprintResult) -> list[Row]:
    """The one-caccd figure again with the idle states held as the bench holds them for its
    daemons. Judged on its own: the row above stays the figure without the hold."""
    how = held(foot) if foot.cpu_dma_latency is not None else "hold refused here"
    shell = ("" if foot.floor_shell_percent is None
             else f", shell {foot.floor_shell_percent:.1f} %")
    return [judged(f"  same, {how} (as cacc bench runs its daemons)",
                   f"{foot.cpu_share_percent:.1f} % (floors under the same hold: wake-up "
                   f"{foot.floor_percent:.1f} %{shell})" + left_cacc(foot), "<= 3 %",
                   foot.cpu_share_percent <= 3.0)]


def headroom_rows(head: HeadroomResult, foot: FootprintResult, foot_remote: FootprintResult,
                  scale: ScaleResult, zero: list[int], foot_tcp: FootprintResult,
                  foot_held: FootprintResult) -> list[Row]:
    """The bench-headroom targets, each judged against its number."""
    relay, remote, tcp = head.idle_on("relay"), head.idle_on("remote"), head.idle_on("relay-tcp")
    assert relay is not None and remote is not None and tcp is not None  # headroom.py runs each
    late = 100.0 * head.busy_hil_late_slots / max(1, head.busy_hil_slots)
    longest = max(zero) if zero else 0
    return [
        judged("Whole bench CPU during paper-5 (relay, event-driven HIL)",
               f"{relay.bench_cores:.2f} cores (relay over TCP: {tcp.bench_cores:.2f}; "
               f"per-channel python-can-remote servers: {remote.bench_cores:.2f}; "
               "fixed-step HIL and remote servers at 95d4312: ~1.3)", "<= 0.5 cores",
               relay.bench_cores <= 0.5),
        judged(f"HIL publication slots sent > 1 ms late, paper-5 idle ({held(relay)})",
               f"{relay.hil_late_slots} of {relay.hil_slots} "
               f"({relay.hil_late_percent:.2f} %)" + in_freezes(relay.hil_late_in_freezes),
               "< 0.1 %", relay.hil_late_percent < 0.1),
        judged("  same, beside a busy process (all busy runs)",
               f"{head.busy_hil_late_slots} of {head.busy_hil_slots} ({late:.2f} %)"
               + in_freezes(head.busy_hil_late_in_freezes)
               + stolen(head.busy_steal, relay.steal),
               "< 0.1 %", late < 0.1),
        *calm_busy_row(head),
        *held_row(head),
        *wake_floor_row(head),
        judged("One caccd at 100 Hz, CPU share of a core (relay bus)",
               f"{foot.cpu_share_percent:.1f} % (relay over TCP: "
               f"{foot_tcp.cpu_share_percent:.1f} %; python-can-remote: "
               f"{foot_remote.cpu_share_percent:.1f} %)" + left_cacc(foot, foot_remote),
               "<= 3 %", foot.cpu_share_percent <= 3.0),
        *daemon_held_row(foot_held),
        judged("paper-5 at real time beside one busy process",
               f"{head.busy_valid} of {len(head.busy)} valid runs "
               f"({head.busy_froze} with a platform stall), "
               f"{head.busy_missed_ticks} missed ticks "
               f"({head.busy_missed_ticks_frozen} in a platform stall)"
               + busy_discarded(head),
               "10 of 10 valid, 0 missed",
               head.busy_valid == len(head.busy) >= 10 and head.busy_missed_ticks == 0),
        judged("Longest platoon at real time with zero missed ticks",
               f"{longest} followers (sizes tried: "
               + ", ".join(str(r.followers) for r in scale.rows)
               + ("" if scale.failed is None else f", {scale.failed.followers}") + ")"
               + first_miss(scale) + discarded_runs(scale), ">= 10 followers",
               longest >= 10),
    ]


if __name__ == "__main__":
    sys.exit(main())
