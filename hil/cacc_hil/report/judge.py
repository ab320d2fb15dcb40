"""The bench report's judgement: the run against the offline simulation, frames, engagement,
memory locks, setpoint timing, load, and whether the machine spoiled it; written as
report.json, load.json and report.md."""

from __future__ import annotations

import dataclasses
import functools
import json
from collections.abc import Iterable

import numpy as np

from cacc import records
from cacc.contract import Codec
from cacc.errors import MissingExtra
from cacc.extras import load_plots
from cacc.metrics import result_metrics
from cacc.sim import SimResult, driver_ticks, simulate
from cacc_hil.hil_records import HilSummary, SlotDeadline, events_of, read_summary
from cacc_hil.platform import load
from cacc_hil.platform.clockmap import first_started_mono
from cacc_hil.platform.retry import run_spoiled
from cacc_hil.report import engagement, setpoints
from cacc_hil.report.forensics import hiccups, missed_ticks, severe
from cacc_hil.report.parse import (
    capture_index,
    channel_frames,
    clock_map,
    daemon_log,
    load_bench,
    started_wall,
)
from cacc_hil.report.record import BenchReport, ChannelFrames
from cacc_hil.report.render import markdown
from cacc_hil.report.tables import (
    Agreement,
    DaemonLog,
    Freeze,
    HilDeadline,
    HilPart,
    LoadSummary,
    ProcessExit,
    SetpointTiming,
)
from cacc_hil.run import BenchRun
from caccd.events import Realtime


def agreement(bench: SimResult, sim: SimResult) -> list[Agreement]:
    rows = []
    for i in range(1, bench.v.shape[1]):
        ok = np.isfinite(bench.s[:, i]) & np.isfinite(sim.s[:, i])
        da = np.abs(bench.a[ok, i] - sim.a[ok, i])
        rows.append(Agreement(
            id=i,
            spacing_max_abs_m=float(np.max(np.abs(bench.s[ok, i] - sim.s[ok, i]))),
            speed_max_abs_mps=float(np.max(np.abs(bench.v[ok, i] - sim.v[ok, i]))),
            accel_max_abs_mps2=float(np.max(da)),
            accel_worst_t=round(float(bench.t[ok][np.argmax(da)]), 3),
            input_delay_s=sim.scenario.followers[i - 1].plant.delay_ticks * sim.scenario.ts))
    return rows


def build_report(run: BenchRun, plot: bool = True) -> BenchReport:
    """The report of ``run``, also written as report.json, load.json and report.md;
    ``plot=False`` leaves out the figure (an emulated machine spends a minute on matplotlib
    alone)."""
    hil = read_summary(run.out)
    daemons = {n: daemon_log(run.out / "logs" / f"caccd-{n}.out") for n in run.names}
    engaged = engagements(run, daemons)
    bench = load_bench(run)
    sim = simulate(run.scenario, engage_ticks=[e.model_tick() for e in engaged])
    daemons = {n: judged_ticks(run, d) for n, d in daemons.items()}
    pngs, no_plot = _plot(run, bench, sim) if plot else ([], None)
    slips = hiccups(run, daemons, hil.dbw_events)
    stalls, overloads = severe(slips)
    report = BenchReport(
        scenario=run.scenario.name, interface=run.interface, sched_fifo=run.fifo,
        cpu_dma_latency=run.dma_latency, cpu_dma_latency_note=run.dma_latency_note,
        time_scale=run.time_scale, wall_seconds=round(run.wall_seconds, 2),
        metrics=result_metrics(bench), simulation_metrics=result_metrics(sim),
        agreement=agreement(bench, sim), engagements=[e.row() for e in engaged],
        hil=HilPart(hil_deadline(run, hil.deadline), hil.dbw_events, hil.mode_changes),
        setpoints=_setpoint_timing(run),
        daemons=daemons, frames=_frames(run, hil, daemons), processes=_processes(run),
        memory_locked=memory_locked(run, daemons),
        all_processes_exited=run.all_exited,
        sd_notify={p.name.removeprefix("caccd "): p.notify.summary(run.time_scale)
                   for p in run.procs if p.notify is not None},
        plots=pngs, no_plot=no_plot, started_wall=started_wall(run),
        load=load_summary(run), hiccups=slips, platform_stalls=stalls, overloads=overloads,
        machine_freezes=_freezes(run), valid=not stalls,
        machine_spoiled=run_spoiled(len(stalls), len(overloads)))
    records.write(report, run.out / "report.json")  # the schema first, then every field
    (run.out / "load.json").write_text(json.dumps([dataclasses.asdict(x) for x in run.load])
                                       + "\n")
    (run.out / "report.md").write_text(markdown(report) + "\n")
    return report


def judged_ticks(run: BenchRun, d: DaemonLog) -> DaemonLog:
    """``d`` with the ticks it missed while the scenario ran (not at start-up or exit),
    each with its cause, and how many of them no platform stall explains."""
    missed = missed_ticks(run, d.overruns_at)
    return dataclasses.replace(
        d, missed_ticks=missed, missed_in_scenario=sum(m.missed for m in missed),
        missed_unexplained=sum(m.missed for m in missed if m.cause not in load.PLATFORM))


def engagements(run: BenchRun, daemons: dict[str, DaemonLog]) -> list[engagement.Engagement]:
    """Each follower's engagement on the scenario's tick grid (``cacc_hil.report.engagement``),
    with the time its engage frame reached the bus from the channel's recording."""
    cm = clock_map(run)
    mono0 = first_started_mono(run.hil_events)
    ts, expected = run.scenario.ts, driver_ticks(run.scenario)[0]
    codec = Codec()
    ticks, frames = [], []
    for i, n in enumerate(run.names):
        ticks.append(engagement.engage_tick(daemons[n].mode_changes, mono0,
                                            None if cm is None else cm.to_scenario, ts,
                                            run.time_scale))
        frame = None
        k, engage_id = run.wire(i).engage_frame(codec)  # the HMI's, or the car's buttons
        capture = run.capture(i, k)
        if cm is not None and capture is not None:
            ids, stamps = capture_index(capture)
            frame = engagement.frame_time(cm.scenario_of(stamps[ids == engage_id]), expected,
                                          ts)
        frames.append(frame)
    return engagement.engagements(ticks, frames, expected, ts)


def _frames(run: BenchRun, hil: HilSummary, daemons: dict[str, DaemonLog]
            ) -> dict[str, ChannelFrames]:
    codec = Codec()
    out = {}
    for i, n in enumerate(run.names):
        wire = run.wire(i)
        c: dict[str, int] = {}
        for k in range(len(wire.channels)):  # every channel of the vehicle's, one row
            capture = run.capture(i, k)
            if capture is None:
                continue
            for name, count in channel_frames(
                    capture, functools.partial(wire.name_of, k, codec=codec)).items():
                c[name] = c.get(name, 0) + count
        c = dict(sorted(c.items()))
        sent = hil.frames[i].sent + (daemons[n].sent or 0)  # incl. shutdown frames
        out[n] = ChannelFrames(c, sum(c.values()), sent, max(0, sent - sum(c.values())))
    return out


def _processes(run: BenchRun) -> list[ProcessExit]:
    return [ProcessExit(p.name, p.exit_code,
                        None if p.exit_seconds is None else round(p.exit_seconds, 3), p.killed)
            for p in run.procs]


def memory_locked(run: BenchRun, daemons: dict[str, DaemonLog]) -> dict[str, str | None]:
    """Each process's ``realtime setting=lock_memory`` result (``caccd.rt.lock_touched``):
    the daemons' as ``daemon_log`` read it, the HIL's from its events, the relay's from its
    output."""
    out = {f"caccd {n}": d.lock_memory for n, d in daemons.items()}
    if any(p.name == "hil" for p in run.procs):
        out["hil"] = _lock_result(events_of(run.hil_events, Realtime))
    if run.interface == "cacc-relay":
        out["relay"] = _lock_result(run.relay_realtime)
    return out


def _lock_result(said: Iterable[Realtime]) -> str | None:
    return next((r.result for r in said if r.setting == "lock_memory"), None)


def late_in_freezes(late: list[list[float]], gaps: list[tuple[float, float]] | None,
                    time_scale: float = 1.0) -> int | None:
    """How many of the HIL's late slots (wall time of the wake-up, lateness in clock ms)
    were late across a stop of the freeze probe (None: no probe under SCHED_FIFO). A slot is
    late from its due time to its wake-up; a stop overlapping that is a machine that ran
    nothing, the probe included. Stops shorter than the probe's gap go unseen, so this is
    a lower bound."""
    if gaps is None:
        return None
    return sum(load.stopped(gaps, wall - ms / 1000 * time_scale, wall) for wall, ms in late)


def _setpoint_timing(run: BenchRun) -> dict[str, SetpointTiming]:
    """Each channel's setpoints against their ticks (``cacc_hil.report.setpoints``), the late ones
    with the cause of their lateness."""
    cm = clock_map(run)
    if cm is None:
        return {}
    k, ts = run.time_scale, run.scenario.ts

    def cause(t: float, late: float) -> str:
        return load.cause(run.load, cm.to_wall(t), run.freezes, before=(late + ts) * k,
                          after=0.0)[0]

    codec = Codec()
    captures, ids = {}, {}
    for i, n in enumerate(run.names):
        k, ids[n] = run.wire(i).setpoint_frame(codec)  # ours, or the car's request
        capture = run.capture(i, k)
        if capture is not None:
            captures[n] = capture_index(capture)
    return setpoints.timing(captures, ids, cm.scenario_of, run.scenario.duration, ts, cause)


def hil_deadline(run: BenchRun, deadline: SlotDeadline) -> HilDeadline:
    """The HIL's slot timing as the report keeps it: the counts, and of the late slots
    how many the machine's freezes explain (their times stay in hil.json)."""
    counts = {k: v for k, v in dataclasses.asdict(deadline).items() if k != "late"}
    return HilDeadline(**counts, late_in_freezes=late_in_freezes(
        [list(x) for x in deadline.late], run.freezes, run.time_scale))


def _freezes(run: BenchRun) -> list[Freeze] | None:
    cm = clock_map(run)
    if run.freezes is None or cm is None:
        return None
    return [Freeze(round(cm.to_scenario(a), 3), round((b - a) * 1000, 1))
            for a, b in run.freezes]


def _plot(run: BenchRun, bench: SimResult, sim: SimResult) -> tuple[list[str], str | None]:
    """The figure's file name, or why there is none."""
    sc = run.scenario
    try:
        plots = load_plots("the bench's plot")
    except MissingExtra as err:
        return [], str(err)
    return [plots.platoon_figure(
        bench, run.out / f"{sc.name}_bench.png",
        title=f"{sc.name} on the HIL bench (solid) and offline (dashed)",
        overlay=sim, overlay_name="offline simulation",
        target_changes=target_changes(run)).name], None


def target_changes(run: BenchRun) -> list[tuple[float, int, int, int]]:
    """(t, vehicle, old ID, new ID) each time another vehicle came into a follower's lane,
    from the world's ``ahead_id`` (a run with traffic has it)."""
    d = np.load(run.out / "hil_trajectories.npz")
    if "ahead_id" not in d.files:
        return []
    ids, t = d["ahead_id"], d["t"]
    return [(float(t[k]), i, int(ids[k - 1, i]), int(ids[k, i]))
            for i in range(1, ids.shape[1]) for k in range(1, len(t))
            if ids[k, i] != ids[k - 1, i] and ids[k - 1, i] and ids[k, i]]


def load_summary(run: BenchRun) -> LoadSummary | None:
    """CPU per process and of the whole bench over the scenario, and the machine's load
    (None: the run never started, or no load was sampled)."""
    cm = clock_map(run)
    if cm is None or not run.load:
        return None
    t0, t1 = cm.t0, cm.to_wall(run.scenario.duration)
    cpu = load.cpu_seconds(run.load, t0, t1)
    w = load.window(run.load, t0, t1)
    seconds = w.seconds if w is not None else run.scenario.duration * run.time_scale
    return LoadSummary(
        seconds=round(seconds, 2), cpu_seconds=cpu,
        bench_cores=round(sum(cpu.values()) / seconds, 3),
        machine_busy=None if w is None else round(w.busy, 3),
        pressure=None if w is None or w.pressure is None else round(w.pressure, 3),
        steal=None if w is None else round(w.steal, 4),
        major_faults=load.major_faults(run.load, t0, t1))
