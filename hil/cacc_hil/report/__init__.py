"""The bench report: trajectories against the offline simulation, metrics, tick statistics,
frames per channel and mode changes, as report.json, report.md and PNGs."""

from __future__ import annotations

import dataclasses
import functools
import json
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cacc.contract import Codec, channel_name
from cacc.errors import MissingExtra
from cacc.extras import load_plots
from cacc.faults import PROCESS_KINDS
from cacc.metrics import result_metrics
from cacc.modes import INPUT_OF, TIMEOUTS, Code
from cacc.sim import SimResult, driver_ticks, simulate
from cacc_hil.platform import load
from cacc_hil.platform.clockmap import ClockMap, first_started_mono
from cacc_hil.platform.retry import run_spoiled
from cacc_hil.report import engagement, setpoints
from cacc_hil.run import BenchRun
from cacc_hil.world import dbw
from caccd.logs import parse


def load_bench(run: BenchRun) -> SimResult:
    d = np.load(run.out / "hil_trajectories.npz")
    return SimResult(run.scenario, "bench", d["t"], d["x"], d["v"], d["a"], d["u"], d["s"], ())


def daemon_log(path: Path) -> dict[str, Any]:
    summaries, modes, errors, overruns = [], [], [], []
    locked: str | None = None  # its lock_memory result (caccd.rt.lock_memory)
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        kv = parse(line)
        ev = kv.get("event")
        if ev == "summary":
            summaries.append(kv)
        elif ev == "mode":
            modes.append({"tick": int(kv["tick"]), "from": kv["previous"], "to": kv["mode"],
                          "reason": kv.get("reason", ""), "code": kv.get("code"),
                          "wall": float(kv["wall"]) if "wall" in kv else None,
                          "due_mono": float(kv["due_mono"]) if "due_mono" in kv else None})
        elif ev == "realtime" and kv.get("setting") == "lock_memory":
            locked = kv.get("result")
        elif ev == "overrun" and "wall" in kv:
            overruns.append({"wall": float(kv["wall"]), "missed": int(kv["missed"])})
        elif kv.get("level") in ("ERROR", "CRITICAL"):
            errors.append(line)

    def col(key: str) -> list[float]:
        return [float(s[key]) for s in summaries if key in s]

    last = summaries[-1] if summaries else {}
    return {
        # each summary line covers its own window of ticks
        "late_p50_ms": float(np.median(col("late_p50_ms"))) if col("late_p50_ms") else None,
        "late_p99_ms": max(col("late_p99_ms"), default=None),
        "late_max_ms": max(col("late_max_ms"), default=None),
        "compute_p99_ms": max(col("compute_p99_ms"), default=None),
        "overruns": int(last.get("overruns", 0)) if last else None,
        "longest_stall": int(last.get("longest_stall", 0)) if last else None,
        "sent": int(last.get("sent", 0)) if last else None,
        "send_failures": int(last.get("send_failures", 0)) if last else None,
        "v2v_filled": int(last.get("v2v_filled", 0)) if last else None,
        "mode_changes": modes,
        "overruns_at": overruns,
        "errors": errors,
        "lock_memory": locked,
    }


CAN_ERR_FLAG, CAN_ERR_BUSERROR = 0x20000000, 0x80  # linux/can.h, as python-can reads them


def capture_index(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Each frame's arbitration id and timestamp in a ``candump -L`` capture, in file order,
    as ``can.LogReader`` reads them (an error frame has id 0). The report reads only these,
    and python-can's reader, which parses every payload byte by byte, took 85 % of a paper-5
    report (a second per pass over four captures here, half a minute in the test VM); one
    pass per capture file, kept while the file is unchanged."""
    st = path.stat()
    return _capture_index(str(path), st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=16)
def _capture_index(path: str, _mtime_ns: int, _size: int) -> tuple[np.ndarray, np.ndarray]:
    ids, stamps = [], []
    with open(path, encoding="ascii", errors="replace") as f:
        for line in f:
            parts = line.split()
            if not parts:
                continue
            can_id = int(parts[2].split("#", 1)[0], 16)
            error = can_id & CAN_ERR_FLAG and can_id & CAN_ERR_BUSERROR
            ids.append(0 if error else can_id & 0x1FFFFFFF)
            stamps.append(float(parts[0][1:-1]))
    return np.array(ids, dtype=np.int64), np.array(stamps)


def channel_frames(path: Path, codec: Codec) -> dict[str, int]:
    ids, _stamps = capture_index(path)
    found, n = np.unique(ids, return_counts=True)
    counts: Counter[str] = Counter()
    for fid, c in zip(found.tolist(), n.tolist(), strict=True):
        counts[codec.name_of(fid) or hex(fid)] += c
    return dict(sorted(counts.items()))


PLATFORM_STALL = 0.035  # s: a gap this long pushes a 10 ms input past a 50 ms timeout
HICCUP_GAP = 0.025  # s: sensor gap that, with delivery delays, can add up to a timeout
HICCUP_LATE = 15.0  # ms a HIL publication slot went out late, ditto
HICCUP_TICKS = 4  # daemon ticks missed at once that are worth a look
COINCIDENT = 0.3  # s: a timeout this close to a hiccup is the hiccup's doing


def clock_map(run: BenchRun) -> ClockMap | None:
    """The run's scenario time against the wall clock of its stamps; None if it never
    started."""
    return ClockMap.of(run.hil_events, run.time_scale)


def started_wall(run: BenchRun) -> float | None:
    cm = clock_map(run)
    return None if cm is None else cm.t0


def hiccups(run: BenchRun, daemons: dict[str, dict[str, Any]],
            dbw_events: Sequence[dict[str, Any]] = ()) -> list[dict[str, Any]]:
    """Every moment the bench's timing slipped during the scenario, each with its cause.

    Slips: a gap in a channel's recorded sensor frames or setpoints, an HIL publication slot
    sent late, a burst of ticks a daemon missed, and a timeout close to one of these: a
    daemon's input timeout or a drive-by-wire's fallback (``dbw_events``, the HIL's). The
    cause (``cacc_hil.platform.load``) is "machine froze" when nothing was running (a frozen virtual
    CPU), "host took the CPUs" when the hypervisor stole more than the bench used of CPUs
    it left idle, else "bench overload" or "other load", whoever kept the CPUs busy. ``severe`` ones
    could have timed an input out (or did): ``platform_stalls`` and ``overloads`` pick them.
    """
    cm = clock_map(run)
    if cm is None:
        return []
    k = run.time_scale
    slips = _frame_gaps(run, cm) + _hil_late(run) + _daemon_bursts(run, daemons, cm)
    for h in slips:
        h["cause"], w = load.cause(run.load, cm.to_wall(h["t"]), run.freezes,
                                   before=load.WINDOW_BEFORE * k, after=load.WINDOW_AFTER * k)
        h["load"] = None if w is None else {
            "busy": round(w.busy, 2), "pressure": None if w.pressure is None
            else round(w.pressure, 2), "bench_cores": round(w.bench, 2),
            "steal": round(w.steal, 2), "major_faults": w.faults}
    timeouts = (_coincident_timeouts(run, daemons, cm, slips)
                + _coincident_fallbacks(run, dbw_events, slips))
    return sorted(slips + timeouts, key=lambda h: h["t"])


def platform_stalls(run: BenchRun, daemons: dict[str, dict[str, Any]],
                    dbw_events: Sequence[dict[str, Any]] = ()) -> list[dict[str, Any]]:
    """Severe slips the bench cannot cause (the machine ran nothing, or the host took the
    CPUs): the daemons' inputs really went missing, but not through the bench, and the run
    no longer compares with the simulation."""
    return severe(hiccups(run, daemons, dbw_events))[0]


def severe(slips: list[dict[str, Any]]) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The severe slips, as (platform stalls, overloads): a cause in ``load.PLATFORM``, or
    any other."""
    bad = [h for h in slips if h["severe"]]
    return ([h for h in bad if h["cause"] in load.PLATFORM],
            [h for h in bad if h["cause"] not in load.PLATFORM])


# the recorded frames whose gaps are slips: the daemon's radar input and its setpoints, the
# drive-by-wire's input (both 10 ms cycles against 50 ms timeouts)
_GAP_FRAMES = {"RADAR_TARGET": ("sensor frames", "radar"), "ACC_SETPOINT": ("setpoints",
                                                                           "setpoint")}


def _frame_gaps(run: BenchRun, cm: ClockMap) -> list[dict[str, Any]]:
    t0, t1 = cm.t0, cm.to_wall(run.scenario.duration)
    codec = Codec()
    ids = {codec.frame_id(n): n for n in _GAP_FRAMES}
    out = []
    for path in run.logs:
        fids, stamps = capture_index(path)
        during = (stamps >= t0) & (stamps <= t1)
        for fid, name in ids.items():
            what, starved = _GAP_FRAMES[name]
            injected = _injected_windows(run, starved).get(path.stem, [])
            # in time order: on vcan two CPUs' backlogs can reach candump out of it
            out += _gaps_in(np.sort(stamps[during & (fids == fid)]), cm,
                            f"{what} on {path.stem}", injected)
    return out


def _gaps_in(stamps: np.ndarray, cm: ClockMap, source: str,
             injected: list[tuple[float, float]]) -> list[dict[str, Any]]:
    if stamps.size < 2:
        return []
    gaps = np.diff(stamps) / cm.time_scale
    out = []
    for j in np.nonzero(gaps >= HICCUP_GAP)[0]:
        t = cm.to_scenario(float(stamps[j]))
        if _within(injected, t):
            continue  # the gap a fault made on purpose
        out.append({"source": source, "t": round(t, 3), "ms": round(float(gaps[j]) * 1000, 1),
                    "severe": bool(gaps[j] >= PLATFORM_STALL)})
    return out


def _hil_late(run: BenchRun) -> list[dict[str, Any]]:
    out = []
    for line in run.hil_events:
        if line.startswith("event=stall"):
            kv = parse(line)
            ms = float(kv["ms"])
            if ms >= HICCUP_LATE:
                out.append({"source": "HIL publication", "t": float(kv["t"]), "ms": ms,
                            "severe": ms >= PLATFORM_STALL * 1000})
    return out


def _daemon_bursts(run: BenchRun, daemons: dict[str, dict[str, Any]],
                   cm: ClockMap) -> list[dict[str, Any]]:
    ts = run.scenario.ts
    stopped = {run.names[f.vehicle - 1] for f in run.scenario.faults if f.kind == "sigstop"}
    out = []
    for name, d in daemons.items():
        for o in d.get("overruns_at", []):
            if name in stopped or o["missed"] < HICCUP_TICKS or o["wall"] < cm.t0:
                continue
            ms = o["missed"] * ts * 1000
            out.append({"source": f"caccd {name} missed {o['missed']} ticks",
                        "t": round(cm.to_scenario(o["wall"]), 3), "ms": round(ms, 1),
                        "severe": ms >= PLATFORM_STALL * 1000})
    return out


def missed_ticks(run: BenchRun, overruns: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Each time a daemon missed ticks while the scenario ran, and why.

    The daemon logs an overrun when it wakes: it could not run from one tick before the
    first missed deadline until then. "machine froze" if a freeze probe stopped inside that
    stretch (its CPU ran nothing), else whoever kept the CPUs busy (``load.cause``)."""
    cm = clock_map(run)
    if cm is None:
        return []
    k, ts = run.time_scale, run.scenario.ts
    out = []
    for o in overruns:
        t = cm.to_scenario(o["wall"])
        if not 0.0 <= t <= run.scenario.duration:
            continue
        why, _ = load.cause(run.load, o["wall"], run.freezes,
                            before=(o["missed"] + 2) * ts * k, after=0.0)
        out.append({"t": round(t, 3), "missed": o["missed"],
                    "cause": why})
    return out


def _coincident_timeouts(run: BenchRun, daemons: dict[str, dict[str, Any]], cm: ClockMap,
                         slips: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Input timeouts in the run that a fault did not cause, next to a slip: the slip's
    doing, so they share its cause."""
    by_input = {w: _injected_windows(run, w) for w in (*_STARVES.values(), "tick loop")}
    out = []
    for name, d in daemons.items():
        for m in d["mode_changes"]:
            if m["code"] not in TIMEOUTS or m["wall"] is None:
                continue
            t = cm.to_scenario(m["wall"])
            starved = INPUT_OF.get(Code(m["code"]), "")
            if _within(by_input.get(starved, {}).get(name, []), t):
                continue
            out += _beside_slip(f"caccd {name}: {m['reason']}", round(t, 3), slips)
    return out


def _beside_slip(source: str, t: float, slips: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """A timeout at scenario time ``t`` as a severe slip with the cause of the slip nearest
    to it within COINCIDENT; none if no slip is that near."""
    near = [h for h in slips if abs(t - h["t"]) <= COINCIDENT]
    if not near:
        return []
    h = min(near, key=lambda h: abs(t - h["t"]))
    return [{"source": f"{source} during a slip", "t": t, "ms": None, "severe": True,
             "cause": h["cause"], "load": h["load"]}]


def _coincident_fallbacks(run: BenchRun, dbw_events: Sequence[dict[str, Any]],
                          slips: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Drive-by-wire fallbacks that no fault caused, next to a slip: the actuator ECU's own
    timeout (its setpoints came too late or not at all), so they share the slip's cause."""
    injected = _injected_windows(run, "setpoint")
    out = []
    for e in dbw_events:
        name = run.names[e["vehicle"] - 1]
        if e["code"] in dbw.FALLBACKS and not _within(injected.get(name, []), e["t"]):
            out += _beside_slip(f"drive-by-wire {name}: {e['event']}", e["t"], slips)
    return out


FAULT_AFTERMATH = 0.3  # s after a fault's end (plus its delay) that its gaps may last


# which input a fault can starve: its frame, or everything the vehicle's daemon reads
_STARVES = {"RADAR_TARGET": "radar", "WHEEL_SPEED": "wheel speed", "IMU_ACCEL": "IMU",
            "ACC_SETPOINT": "setpoint",  # the drive-by-wire's input
            "DRIVER_HMI": "HMI", "V2V_IN": "V2V"}


def _injected_windows(run: BenchRun, what: str = "radar"
                      ) -> dict[str, list[tuple[float, float]]]:
    """Scenario-time windows in which each channel's faults may starve input ``what`` (the
    radar frames the gap check reads, or the input a timeout names), so that its gaps and
    timeouts there are the fault's, not the machine's."""
    out: dict[str, list[tuple[float, float]]] = {}
    for f in run.scenario.faults:
        starved = ({"V2V"} if f.kind in ("v2v_loss", "v2v_latency")
                   else {_STARVES.get(f.frame or "", "")} if f.frame
                   else set(_STARVES.values()) | {"tick loop"} if f.kind in PROCESS_KINDS
                   else set())
        if what in starved:
            out.setdefault(run.names[f.vehicle - 1], []).append(
                (f.start - 0.02, f.end + f.delay + FAULT_AFTERMATH))
    return out


def _within(windows: list[tuple[float, float]], t: float) -> bool:
    return any(a <= t <= b for a, b in windows)


def agreement(bench: SimResult, sim: SimResult) -> list[dict[str, Any]]:
    rows = []
    for i in range(1, bench.v.shape[1]):
        ok = np.isfinite(bench.s[:, i]) & np.isfinite(sim.s[:, i])
        da = np.abs(bench.a[ok, i] - sim.a[ok, i])
        rows.append({
            "id": i,
            "spacing_max_abs_m": float(np.max(np.abs(bench.s[ok, i] - sim.s[ok, i]))),
            "speed_max_abs_mps": float(np.max(np.abs(bench.v[ok, i] - sim.v[ok, i]))),
            "accel_max_abs_mps2": float(np.max(da)),
            # when, and the input delay before it: the setpoints that led there
            "accel_worst_t": round(float(bench.t[ok][np.argmax(da)]), 3),
            "input_delay_s": sim.scenario.followers[i - 1].plant.delay_ticks * sim.scenario.ts,
        })
    return rows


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
        return dataclasses.asdict(self)


def build_report(run: BenchRun, plot: bool = True) -> BenchReport:
    """The report of ``run``, also written as report.json, load.json and report.md;
    ``plot=False`` leaves out the figure (an emulated machine spends a minute on matplotlib
    alone)."""
    hil = json.loads((run.out / "hil.json").read_text())
    daemons = {n: daemon_log(run.out / "logs" / f"caccd-{n}.out") for n in run.names}
    engaged = engagements(run, daemons)
    bench = load_bench(run)
    sim = simulate(run.scenario, engage_ticks=[e.model_tick() for e in engaged])
    for d in daemons.values():  # ticks missed while the scenario ran (not at start-up or exit)
        d["missed_ticks"] = missed_ticks(run, d["overruns_at"])
        d["missed_in_scenario"] = sum(m["missed"] for m in d["missed_ticks"])
        d["missed_unexplained"] = sum(m["missed"] for m in d["missed_ticks"]
                                      if m["cause"] not in load.PLATFORM)
    pngs, no_plot = _plot(run, bench, sim) if plot else ([], None)
    slips = hiccups(run, daemons, hil["dbw_events"])
    stalls, overloads = severe(slips)
    report = BenchReport(
        scenario=run.scenario.name, interface=run.interface, sched_fifo=run.fifo,
        cpu_dma_latency=run.dma_latency, cpu_dma_latency_note=run.dma_latency_note,
        time_scale=run.time_scale, wall_seconds=round(run.wall_seconds, 2),
        metrics=result_metrics(bench), simulation_metrics=result_metrics(sim),
        agreement=agreement(bench, sim), engagements=[e.as_json() for e in engaged],
        hil={"deadline": hil_deadline(run, hil["deadline"]),
             **{k: hil[k] for k in ("dbw_events", "mode_changes")}},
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
    (run.out / "report.json").write_text(json.dumps(report.as_json(), indent=2) + "\n")
    (run.out / "load.json").write_text(json.dumps([dataclasses.asdict(x) for x in run.load])
                                       + "\n")
    (run.out / "report.md").write_text(markdown(report) + "\n")
    return report


def engagements(run: BenchRun, daemons: dict[str, dict[str, Any]]
                ) -> list[engagement.Engagement]:
    """Each follower's engagement on the scenario's tick grid (``cacc_hil.report.engagement``),
    with the time its engage frame reached the bus from the channel's recording."""
    cm = clock_map(run)
    mono0 = first_started_mono(run.hil_events)
    ts, expected = run.scenario.ts, driver_ticks(run.scenario)[0]
    captures = {p.stem: p for p in run.logs}
    hmi = Codec().frame_id("DRIVER_HMI")
    ticks, frames = [], []
    for n in run.names:
        ticks.append(engagement.engage_tick(daemons[n]["mode_changes"], mono0,
                                            None if cm is None else cm.to_scenario, ts,
                                            run.time_scale))
        frame = None
        if cm is not None and n in captures:
            ids, stamps = capture_index(captures[n])
            frame = engagement.frame_time(cm.scenario_of(stamps[ids == hmi]), expected, ts)
        frames.append(frame)
    return engagement.engagements(ticks, frames, expected, ts)


def _frames(run: BenchRun, hil: dict[str, Any], daemons: dict[str, dict[str, Any]]
            ) -> dict[str, ChannelFrames]:
    codec = Codec()
    counts = {p.stem: channel_frames(p, codec) for p in run.logs}
    out = {}
    for i, n in enumerate(run.names):
        c = counts.get(n, {})
        sent = hil["frames"][i]["sent"] + (daemons[n]["sent"] or 0)  # incl. shutdown frames
        out[n] = ChannelFrames(c, sum(c.values()), sent, max(0, sent - sum(c.values())))
    return out


def _in_freezes(hd: dict[str, Any]) -> str:
    n = hd.get("late_in_freezes")
    return "" if n is None or not hd["late_slots"] else f" ({n} across a machine freeze)"


def _processes(run: BenchRun) -> list[dict[str, Any]]:
    return [{"name": p.name, "exit_code": p.exit_code,
             "exit_seconds": None if p.exit_seconds is None else round(p.exit_seconds, 3),
             "killed": p.killed} for p in run.procs]


def memory_locked(run: BenchRun, daemons: dict[str, dict[str, Any]]
                  ) -> dict[str, str | None]:
    """Each process's ``realtime setting=lock_memory`` result (``caccd.rt.lock_touched``):
    the daemons' as ``daemon_log`` read it, the HIL's from its events, the relay's from its
    output."""
    out = {f"caccd {n}": d["lock_memory"] for n, d in daemons.items()}
    if any(p.name == "hil" for p in run.procs):
        out["hil"] = _lock_result(parse(x) for x in run.hil_events
                                  if x.startswith("event=realtime"))
    if run.interface == "cacc-relay":
        out["relay"] = _lock_result(run.relay_realtime)
    return out


def _lock_result(events: Iterable[dict[str, str]]) -> str | None:
    return next((kv.get("result") for kv in events
                 if kv.get("event") == "realtime" and kv.get("setting") == "lock_memory"), None)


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


def _setpoint_timing(run: BenchRun) -> dict[str, dict[str, Any]]:
    """Each channel's setpoints against their ticks (``cacc_hil.report.setpoints``), the late ones
    with the cause of their lateness."""
    cm = clock_map(run)
    if cm is None:
        return {}
    k, ts = run.time_scale, run.scenario.ts

    def cause(t: float, late: float) -> str:
        return load.cause(run.load, cm.to_wall(t), run.freezes, before=(late + ts) * k,
                          after=0.0)[0]

    return setpoints.timing({p.stem: capture_index(p) for p in run.logs},
                            Codec().frame_id("ACC_SETPOINT"), cm.scenario_of,
                            run.scenario.duration, ts, cause)


def hil_deadline(run: BenchRun, deadline: dict[str, Any]) -> dict[str, Any]:
    """The HIL's slot timing as the report keeps it: the counts, and of the late slots
    how many the machine's freezes explain (their times stay in hil.json)."""
    out = {k: v for k, v in deadline.items() if k != "late"}
    out["late_in_freezes"] = late_in_freezes(deadline.get("late", []), run.freezes,
                                             run.time_scale)
    return out


def _freezes(run: BenchRun) -> list[dict[str, Any]] | None:
    cm = clock_map(run)
    if run.freezes is None or cm is None:
        return None
    return [{"t": round(cm.to_scenario(a), 3), "ms": round((b - a) * 1000, 1)}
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
        overlay=sim, overlay_name="offline simulation").name], None


def load_summary(run: BenchRun) -> dict[str, Any]:
    """CPU per process and of the whole bench over the scenario, and the machine's load."""
    cm = clock_map(run)
    if cm is None or not run.load:
        return {}
    t0, t1 = cm.t0, cm.to_wall(run.scenario.duration)
    cpu = load.cpu_seconds(run.load, t0, t1)
    w = load.window(run.load, t0, t1)
    seconds = w.seconds if w is not None else run.scenario.duration * run.time_scale
    return {"seconds": round(seconds, 2), "cpu_seconds": cpu,
            "bench_cores": round(sum(cpu.values()) / seconds, 3),
            "machine_busy": None if w is None else round(w.busy, 3),
            "pressure": None if w is None or w.pressure is None else round(w.pressure, 3),
            "steal": None if w is None else round(w.steal, 4),
            "major_faults": load.major_faults(run.load, t0, t1)}


def summary_text(r: BenchReport) -> str:
    fifo = r.sched_fifo
    lines = [f"{r.scenario} on the HIL bench ({r.interface} buses, "
             + (f"SCHED_FIFO {fifo}" if fifo else "default scheduling")
             + (f", cpu_dma_latency {r.cpu_dma_latency} us" if r.cpu_dma_latency is not None
                else f", cpu_dma_latency {r.cpu_dma_latency_note}")
             + f"), wall time {r.wall_seconds:.1f} s"]
    if r.time_scale != 1.0:
        lines[0] += (f", {r.time_scale:g}x slow motion (times below are scenario "
                     "seconds)")
    lines.append(f"{'veh':>3} {'|e|_2':>7} {'peak|e|':>7} {'final ds':>8} {'min s':>6} "
                 f"{'ds vs sim':>9} {'dv vs sim':>9} {'late p99':>8} {'overruns':>8}")
    agree = {a["id"]: a for a in r.agreement}
    for v in r.metrics["vehicles"]:
        i = v["id"]
        if i == 0:
            continue
        d = r.daemons[channel_name(i)]
        a = agree[i]
        lines.append(
            f"{i:>3} {v['speed_error_l2']:>7.3f} {v['speed_error_peak']:>7.3f} "
            f"{v['final_spacing_error']:>8.3f} {v['min_spacing']:>6.2f} "
            f"{a['spacing_max_abs_m']:>8.3f}m {a['speed_max_abs_mps']:>7.3f}m/s "
            f"{_ms(d['late_p99_ms']):>8} {d['overruns'] if d['overruns'] is not None else '?':>8}")
    ratios = r.metrics["accel_ratios"]
    if ratios:
        lines.append("||a_i||/||a_i-1||: " + ", ".join(f"{x['id']}: {x['ratio']:.3f}"
                                                       for x in ratios))
    hd = r.hil["deadline"]
    lines.append(f"HIL publication slots: lateness p50 {hd['lateness_p50']:.3f} ms, "
                 f"p99 {hd['lateness_p99']:.3f} ms, max {hd['lateness_max']:.2f} ms, "
                 f"late > 1 ms {hd['late_slots']} of {hd['slots']}{_in_freezes(hd)}, "
                 f"skipped {hd['skipped_slots']}")
    ld = r.load
    if ld:
        lines.append(f"bench CPU during the scenario: {ld['bench_cores']:.2f} cores ("
                     + ", ".join(f"{n} {c:.1f} s" for n, c in ld["cpu_seconds"].items())
                     + f"); machine busy {ld['machine_busy']:.0%}{_stolen(ld)}"
                     + _faults_text(ld.get("major_faults") or {}))
    lines += [stall_line(st) for st in (*r.platform_stalls, *r.overloads)]
    missing = sum(f.missing for f in r.frames.values())
    lines.append(f"frames missing from the recordings: {missing}; DBW events: "
                 f"{len(r.hil['dbw_events'])}; processes all exited: "
                 f"{'yes' if r.all_processes_exited else 'NO'}")
    if r.no_plot:
        lines.append(f"no plot: {r.no_plot}")
    return "\n".join(lines)


def _stolen(ld: dict[str, Any]) -> str:
    """The part of "busy" the hypervisor took (steal: a virtual CPU that wanted to run and
    did not), when there was any: busy counts all time not idle, steal included."""
    steal = ld.get("steal")
    return f", {steal:.0%} stolen by the host" if steal is not None and steal >= 0.005 else ""


def _faults_text(faults: dict[str, int]) -> str:
    """The bench's page faults that read from disk, by process, when there were any: each
    stopped its process for the disk's time."""
    if not faults:
        return ""
    return (f"; {sum(faults.values())} page faults read from disk ("
            + ", ".join(f"{n} {k}" for n, k in faults.items()) + ")")


def stall_line(h: dict[str, Any]) -> str:
    """A severe slip's line in the summary: a platform stall names what the machine did
    (``load.PLATFORM``), any other is a bench failure."""
    if h["cause"] in load.PLATFORM:
        return (f"PLATFORM STALL ({h['cause']}): {slip_text(h)}; the daemons saw a real "
                "input loss, the run does not compare with the simulation")
    return f"{h['cause'].upper()}: {slip_text(h)}; a bench failure, not a platform stall"


def slip_text(h: dict[str, Any]) -> str:
    length = f" for {h['ms']:.0f} ms" if h["ms"] is not None else ""
    ld = h.get("load")
    faults = f", {ld['major_faults']} page faults read from disk" if ld and ld.get(
        "major_faults") else ""
    how = (f" (CPUs {ld['busy']:.0%} busy{_stolen(ld)}, bench {ld['bench_cores']:.2f} cores"
           f"{faults})" if ld else "")
    return f"{h['source']}{length} at t = {h['t']:.2f} s{how}"


def _setpoint_section(r: BenchReport) -> list[str]:
    out = ["", "## Setpoints at the drive-by-wire", "",
           "When each setpoint reached the bus after its tick (the drive-by-wire acts then; "
           "the simulation at the tick itself).", "",
           f"| channel | setpoints | p50 | p99 | max | ≥ {setpoints.SETPOINT_LATE * 1000:g} ms |",
           "| --- | --- | --- | --- | --- | --- |"]
    for n, d in r.setpoints.items():
        out.append(f"| {n} | {d['setpoints']} | {_ms(d['late_p50_ms'])} | "
                   f"{_ms(d['late_p99_ms'])} | {_ms(d['late_max_ms'])} | {d['late_count']} |")
    late = [f"- {n}: " + ", ".join(setpoints.late_text(s) for s in d["late"])
            for n, d in r.setpoints.items() if d["late"]]
    return out + (["", f"The late ones ({setpoints.LISTED} a channel at most, the most late):",
                   *late] if late else [])


def _ms(x: float | None) -> str:
    return "?" if x is None else f"{x:.3f}ms"


def _engagement_line(r: BenchReport) -> str:
    """The simulation engages each vehicle when its daemon did: say so where it differs."""
    odd = [e for e in r.engagements if e["tick"] != e["expected"] or not e["ok"]]
    if not odd:
        ticks = sorted({e["expected"] for e in r.engagements})
        return (f"Every daemon engaged at tick {', '.join(map(str, ticks))}, as scripted."
                if ticks else "No follower.")
    return "Engagement (the simulation follows the daemons): " + "; ".join(
        ("" if e["ok"] else "**") + e["text"] + ("" if e["ok"] else "**") for e in odd) + "."


def _locked_line(locked: dict[str, str | None]) -> str:
    results = set(locked.values())
    if len(results) == 1:
        return f"{next(iter(results)) or 'not logged'} in every process"
    return ", ".join(f"{n} {v or 'not logged'}" for n, v in locked.items())


def markdown(r: BenchReport) -> str:
    out = [f"# Bench report: {r.scenario}", "",
           f"Buses: {r.interface}. Wall time {r.wall_seconds:.1f} s. "
           f"All processes exited: {'yes' if r.all_processes_exited else 'NO'}. "
           f"Memory locked: {_locked_line(r.memory_locked)}."
           + (f" Run {r.time_scale:g}x slower than real time (timings below are "
              "scenario seconds)." if r.time_scale != 1.0 else ""), "",
           *([f"![platoon]({r.plots[0]})", ""] if r.plots else [])]
    out += _metrics_section(r)
    out += _agreement_section(r)
    out += ["", _engagement_line(r)]
    out += _setpoint_section(r)
    out += _tick_section(r)
    out += _sd_notify_section(r)
    out += _frames_section(r)
    out += ["", "## Timing slips and their causes", ""]
    out += [f"- {'**' if h['severe'] else ''}{h['cause']}{'**' if h['severe'] else ''}: "
            f"{slip_text(h)}" for h in r.hiccups] or ["None."]
    out += _cpu_section(r.load)
    out += _modes_section(r)
    return "\n".join(out)


def _metrics_section(r: BenchReport) -> list[str]:
    out = ["## Metrics (bench)", "",
           "| vehicle | ‖e‖₂ | peak \\|e\\| | final spacing error | min spacing |",
           "| --- | --- | --- | --- | --- |"]
    for v in r.metrics["vehicles"][1:]:
        out.append(f"| {v['id']} | {v['speed_error_l2']:.3f} | {v['speed_error_peak']:.3f} | "
                   f"{v['final_spacing_error']:.3f} m | {v['min_spacing']:.2f} m |")
    ratios = ", ".join(f"{x['id']}: {x['ratio']:.3f}" for x in r.metrics["string_ratios"])
    accel = ", ".join(f"{x['id']}: {x['ratio']:.3f}" for x in r.metrics["accel_ratios"])
    return [*out, "", f"String-stability ratios: ‖e_i‖/‖e_{{i-1}}‖ {ratios or '–'}; "
                      f"‖a_i‖/‖a_{{i-1}}‖ {accel or '–'}"]


def _agreement_section(r: BenchReport) -> list[str]:
    out = ["", "## Agreement with the offline simulation", "",
           "| vehicle | max \\|Δs\\| | max \\|Δv\\| | max \\|Δa\\| |",
           "| --- | --- | --- | --- |"]
    return out + [f"| {a['id']} | {a['spacing_max_abs_m']:.4f} m | "
                  f"{a['speed_max_abs_mps']:.4f} m/s | {a['accel_max_abs_mps2']:.4f} m/s² |"
                  for a in r.agreement]


def _tick_section(r: BenchReport) -> list[str]:
    out = ["", "## Tick statistics", "",
           "| node | wake p50 | wake p99 | wake max | compute p99 | overruns |",
           "| --- | --- | --- | --- | --- | --- |"]
    for n, d in r.daemons.items():
        out.append(f"| caccd {n} | {_ms(d['late_p50_ms'])} | {_ms(d['late_p99_ms'])} | "
                   f"{_ms(d['late_max_ms'])} | {_ms(d['compute_p99_ms'])} | {d['overruns']} |")
    hd = r.hil["deadline"]
    out.append(f"| HIL (publication slots) | {hd['lateness_p50']:.3f}ms | "
               f"{hd['lateness_p99']:.3f}ms | {hd['lateness_max']:.3f}ms | "
               f"{hd['compute_p99']:.3f}ms | {hd['skipped_slots']} |")
    return out


def _sd_notify_section(r: BenchReport) -> list[str]:
    out = ["", "## sd_notify (as systemd would see it)", "",
           "| daemon | READY | watchdog pings | largest gap | WatchdogSec | STOPPING |",
           "| --- | --- | --- | --- | --- | --- |"]
    for n, w in r.sd_notify.items():
        gap = "–" if w["max_ping_gap_s"] is None else f"{w['max_ping_gap_s']:.3f} s"
        out.append(f"| {n} | {'yes' if w['ready'] else 'NO'} | {w['watchdog_pings']} | {gap} | "
                   f"{w['watchdog_sec']:g} s | {'yes' if w['stopping'] else 'NO'} |")
    return out


def _frames_section(r: BenchReport) -> list[str]:
    out = ["", "## Frames per channel", "", "| channel | frames recorded | missing |",
           "| --- | --- | --- |"]
    for n, f in r.frames.items():
        detail = ", ".join(f"{k} {v}" for k, v in f.counts.items())
        out.append(f"| {n} | {f.recorded} ({detail}) | {f.missing} |")
    return out


def _cpu_section(ld: dict[str, Any] | None) -> list[str]:
    if not ld:
        return []
    out = ["", "## CPU during the scenario", "", "| process | CPU s | share of a core |",
           "| --- | --- | --- |"]
    out += [f"| {n} | {c:.2f} | {c / ld['seconds']:.1%} |" for n, c in ld["cpu_seconds"].items()]
    pressure = f", CPU pressure {ld['pressure']:.0%}" if ld["pressure"] is not None else ""
    return [*out, f"| **bench** | {sum(ld['cpu_seconds'].values()):.2f} | "
                  f"{ld['bench_cores']:.1%} |", "",
                  f"Machine: CPUs {ld['machine_busy']:.0%} busy{_stolen(ld)}{pressure}."]


def _modes_section(r: BenchReport) -> list[str]:
    out = ["", "## Mode changes", ""]
    for n, d in r.daemons.items():
        out += [f"- {n} tick {m['tick']}: {m['from']} → {m['to']} ({m['reason']})"
                for m in d["mode_changes"]]
    return out + [f"- drive-by-wire of vehicle {e['vehicle']} at t = {e['t']} s: {e['event']}"
                  for e in r.hil["dbw_events"]]
