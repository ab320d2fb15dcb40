"""The bench report: trajectories against the offline simulation, metrics, tick statistics,
frames per channel and mode changes, as report.json, report.md and PNGs."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import Any

import can
import numpy as np

from cacc.cli.simulate import result_metrics
from cacc.contract import Codec
from cacc.sim import SimResult, simulate
from caccd.logs import parse

from .bench import BenchRun


def load_bench(run: BenchRun) -> SimResult:
    d = np.load(run.out / "hil_trajectories.npz")
    return SimResult(run.scenario, "bench", d["t"], d["x"], d["v"], d["a"], d["u"], d["s"], ())


def daemon_log(path: Path) -> dict[str, Any]:
    summaries, modes, errors = [], [], []
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        kv = parse(line)
        ev = kv.get("event")
        if ev == "summary":
            summaries.append(kv)
        elif ev == "mode":
            modes.append({"tick": int(kv["tick"]), "from": kv["previous"], "to": kv["mode"],
                          "reason": kv.get("reason", ""),
                          "wall": float(kv["wall"]) if "wall" in kv else None})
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
        "errors": errors,
    }


def channel_frames(path: Path, codec: Codec) -> dict[str, int]:
    counts: Counter[str] = Counter()
    for msg in can.LogReader(str(path)):
        counts[codec.name_of(msg.arbitration_id) or hex(msg.arbitration_id)] += 1
    return dict(sorted(counts.items()))


PLATFORM_STALL = 0.035  # s: a gap this long pushes a 10 ms input past a 50 ms timeout
HICCUP_GAP = 0.025  # s: sensor gap that, with delivery delays, can add up to a timeout
HICCUP_STEPS = 15  # HIL steps missed at once, ditto
COINCIDENT = 0.3  # s: a timeout this close to a hiccup is the hiccup's doing


def started_wall(run: BenchRun) -> float | None:
    for line in run.hil_events:
        if line.startswith("event=started"):
            return float(parse(line)["wall"])
    return None


def platform_stalls(run: BenchRun, daemons: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """Moments the machine itself froze a process or a bus: the bench's sensor frames stop
    on a channel (HIL or bus server not running), or a daemon misses a burst of ticks.

    The daemons react correctly to such a gap (their inputs really were missing), but the run
    then no longer compares with the simulation.
    """
    t0 = started_wall(run)
    stalls: list[dict[str, Any]] = []
    if t0 is None:
        return stalls
    injected = _injected_windows(run, "radar")
    k = run.time_scale  # wall stamps -> scenario seconds
    t1 = t0 + run.scenario.duration * k
    radar = Codec().frame_id("RADAR_TARGET")
    hiccups: list[float] = []  # scenario times of smaller freezes
    for path in run.logs:
        stamps = np.array([m.timestamp for m in can.LogReader(str(path))
                           if m.arbitration_id == radar and t0 <= m.timestamp <= t1])
        if stamps.size < 2:
            continue
        gaps = np.diff(stamps) / k
        channel = path.stem
        for j in np.nonzero(gaps >= HICCUP_GAP)[0]:
            if _within(injected.get(channel, []), float(stamps[j] - t0) / k):
                continue  # the gap a fault made on purpose
            hiccups.append(float(stamps[j] - t0) / k)
            if gaps[j] >= PLATFORM_STALL:
                stalls.append({"source": f"sensor frames on {path.stem}",
                               "t": round(float(stamps[j] - t0) / k, 3),
                               "ms": round(float(gaps[j]) * 1000, 1)})
    for line in run.hil_events:
        if line.startswith("event=stall"):
            kv = parse(line)
            if int(kv["steps"]) >= HICCUP_STEPS:
                hiccups.append(float(kv["t"]))
    ts = run.scenario.ts
    stopped = {run.names[f.vehicle - 1] for f in run.scenario.faults if f.kind == "sigstop"}
    by_input = {w: _injected_windows(run, w) for w in (*_STARVES.values(), "tick loop")}
    for name, d in daemons.items():
        if name not in stopped and d["longest_stall"] is not None \
                and d["longest_stall"] * ts >= PLATFORM_STALL:
            stalls.append({"source": f"caccd {name}", "t": None,
                           "ms": round(d["longest_stall"] * ts * 1000, 1)})
        # an input timeout in a fault-free run, right where the machine froze
        for m in d["mode_changes"]:
            if "timeout" not in m["reason"] or m["wall"] is None:
                continue
            t = (m["wall"] - t0) / k
            starved = next((w for w in by_input if m["reason"].startswith(w)), "")
            if _within(by_input.get(starved, {}).get(name, []), t):
                continue
            if any(abs(t - h) <= COINCIDENT for h in hiccups):
                stalls.append({"source": f"caccd {name}: {m['reason']} during a hiccup",
                               "t": round(t, 3), "ms": None})
    return stalls


FAULT_AFTERMATH = 0.3  # s after a fault's end (plus its delay) that its gaps may last


# which input a fault can starve: its frame, or everything the vehicle's daemon reads
_STARVES = {"RADAR_TARGET": "radar", "WHEEL_SPEED": "wheel speed", "IMU_ACCEL": "IMU",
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
                   else set(_STARVES.values()) | {"tick loop"} if f.kind in ("sigstop",
                                                                             "sigkill")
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
        rows.append({
            "id": i,
            "spacing_max_abs_m": float(np.max(np.abs(bench.s[ok, i] - sim.s[ok, i]))),
            "speed_max_abs_mps": float(np.max(np.abs(bench.v[ok, i] - sim.v[ok, i]))),
            "accel_max_abs_mps2": float(np.max(np.abs(bench.a[ok, i] - sim.a[ok, i]))),
        })
    return rows


def build_report(run: BenchRun) -> dict[str, Any]:
    from cacc import plots

    sc = run.scenario
    bench = load_bench(run)
    sim = simulate(sc)
    hil = json.loads((run.out / "hil.json").read_text())
    codec = Codec()
    daemons = {n: daemon_log(run.out / "logs" / f"caccd-{n}.out") for n in run.names}
    frames = {p.stem: channel_frames(p, codec) for p in run.logs}
    for i, n in enumerate(run.names):
        recorded = sum(frames.get(n, {}).values())
        sent = hil["frames"][i]["sent"] + (daemons[n]["sent"] or 0)  # incl. shutdown frames
        frames[n]["_recorded"] = recorded
        frames[n]["_sent_by_hil_and_daemon"] = sent
        frames[n]["_missing"] = max(0, sent - recorded)
    png = plots.platoon_figure(bench, run.out / f"{sc.name}_bench.png",
                               title=f"{sc.name} on the HIL bench (solid) and offline (dashed)",
                               overlay=sim, overlay_name="offline simulation")
    report = {
        "scenario": sc.name,
        "interface": run.interface,
        "time_scale": run.time_scale,
        "wall_seconds": round(run.wall_seconds, 2),
        "metrics": result_metrics(bench),
        "simulation_metrics": result_metrics(sim),
        "agreement": agreement(bench, sim),
        "hil": {"deadline": hil["deadline"], "dbw_events": hil["dbw_events"],
                "mode_changes": hil["mode_changes"]},
        "daemons": daemons,
        "frames": frames,
        "processes": [{"name": p.name, "exit_code": p.exit_code,
                       "exit_seconds": None if p.exit_seconds is None
                       else round(p.exit_seconds, 3), "killed": p.killed} for p in run.procs],
        "all_processes_exited": run.all_exited,
        "sd_notify": {p.name.removeprefix("caccd "): p.notify.summary(run.time_scale)
                      for p in run.procs if p.notify is not None},
        "plots": [png.name],
    }
    report["platform_stalls"] = platform_stalls(run, daemons)
    report["valid"] = not report["platform_stalls"]
    (run.out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    (run.out / "report.md").write_text(markdown(report) + "\n")
    return report


def summary_text(r: dict[str, Any]) -> str:
    lines = [f"{r['scenario']} on the HIL bench ({r['interface']} buses), "
             f"wall time {r['wall_seconds']:.1f} s"]
    if r.get("time_scale", 1.0) != 1.0:
        lines[0] += (f", {r['time_scale']:g}x slow motion (times below are scenario "
                     "seconds)")
    lines.append(f"{'veh':>3} {'|e|_2':>7} {'peak|e|':>7} {'final ds':>8} {'min s':>6} "
                 f"{'ds vs sim':>9} {'dv vs sim':>9} {'late p99':>8} {'overruns':>8}")
    agree = {a["id"]: a for a in r["agreement"]}
    for v in r["metrics"]["vehicles"]:
        i = v["id"]
        if i == 0:
            continue
        d = r["daemons"][f"vcan{i}"]
        a = agree[i]
        lines.append(
            f"{i:>3} {v['speed_error_l2']:>7.3f} {v['speed_error_peak']:>7.3f} "
            f"{v['final_spacing_error']:>8.3f} {v['min_spacing']:>6.2f} "
            f"{a['spacing_max_abs_m']:>8.3f}m {a['speed_max_abs_mps']:>7.3f}m/s "
            f"{_ms(d['late_p99_ms']):>8} {d['overruns'] if d['overruns'] is not None else '?':>8}")
    ratios = r["metrics"]["accel_ratios"]
    if ratios:
        lines.append("||a_i||/||a_i-1||: " + ", ".join(f"{x['id']}: {x['ratio']:.3f}"
                                                       for x in ratios))
    hd = r["hil"]["deadline"]
    lines.append(f"HIL plant steps: lateness p50 {hd['lateness_p50']:.3f} ms, "
                 f"p99 {hd['lateness_p99']:.3f} ms, max {hd['lateness_max']:.2f} ms, "
                 f"overruns {hd['overruns']}, longest stall {hd['longest_stall_steps']} steps")
    for st in r["platform_stalls"]:
        when = f" at t = {st['t']:.2f} s" if st["t"] is not None else ""
        length = f" for {st['ms']:.0f} ms" if st["ms"] is not None else ""
        lines.append(f"PLATFORM STALL: {st['source']}{length}{when}; the daemons saw a real "
                     "input loss, the run does not compare with the simulation")
    missing = sum(f["_missing"] for f in r["frames"].values())
    lines.append(f"frames missing from the recordings: {missing}; DBW events: "
                 f"{len(r['hil']['dbw_events'])}; processes all exited: "
                 f"{'yes' if r['all_processes_exited'] else 'NO'}")
    return "\n".join(lines)


def _ms(x: float | None) -> str:
    return "?" if x is None else f"{x:.3f}ms"


def markdown(r: dict[str, Any]) -> str:
    out = [f"# Bench report: {r['scenario']}", "",
           f"Buses: {r['interface']}. Wall time {r['wall_seconds']:.1f} s. "
           f"All processes exited: {'yes' if r['all_processes_exited'] else 'NO'}."
           + (f" Run {r['time_scale']:g}x slower than real time (timings below are "
              "scenario seconds)." if r.get("time_scale", 1.0) != 1.0 else ""), "",
           f"![platoon]({r['plots'][0]})", "", "## Metrics (bench)", "",
           "| vehicle | ‖e‖₂ | peak \\|e\\| | final spacing error | min spacing |",
           "| --- | --- | --- | --- | --- |"]
    for v in r["metrics"]["vehicles"][1:]:
        out.append(f"| {v['id']} | {v['speed_error_l2']:.3f} | {v['speed_error_peak']:.3f} | "
                   f"{v['final_spacing_error']:.3f} m | {v['min_spacing']:.2f} m |")
    out += ["", "String-stability ratios: ‖e_i‖/‖e_{i-1}‖ "
            + (", ".join(f"{x['id']}: {x['ratio']:.3f}" for x in r["metrics"]["string_ratios"])
               or "–")
            + "; ‖a_i‖/‖a_{i-1}‖ "
            + (", ".join(f"{x['id']}: {x['ratio']:.3f}" for x in r["metrics"]["accel_ratios"])
               or "–"), "",
            "## Agreement with the offline simulation", "",
            "| vehicle | max \\|Δs\\| | max \\|Δv\\| | max \\|Δa\\| |", "| --- | --- | --- | --- |"]
    for a in r["agreement"]:
        out.append(f"| {a['id']} | {a['spacing_max_abs_m']:.4f} m | "
                   f"{a['speed_max_abs_mps']:.4f} m/s | {a['accel_max_abs_mps2']:.4f} m/s² |")
    out += ["", "## Tick statistics", "",
            "| node | wake p50 | wake p99 | wake max | compute p99 | overruns |",
            "| --- | --- | --- | --- | --- | --- |"]
    for n, d in r["daemons"].items():
        out.append(f"| caccd {n} | {_ms(d['late_p50_ms'])} | {_ms(d['late_p99_ms'])} | "
                   f"{_ms(d['late_max_ms'])} | {_ms(d['compute_p99_ms'])} | {d['overruns']} |")
    hd = r["hil"]["deadline"]
    out.append(f"| HIL (1 ms step) | {hd['lateness_p50']:.3f}ms | {hd['lateness_p99']:.3f}ms | "
               f"{hd['lateness_max']:.3f}ms | {hd['compute_p99']:.3f}ms | {hd['overruns']} |")
    out += ["", "## sd_notify (as systemd would see it)", "",
            "| daemon | READY | watchdog pings | largest gap | WatchdogSec | STOPPING |",
            "| --- | --- | --- | --- | --- | --- |"]
    for n, w in r.get("sd_notify", {}).items():
        gap = "–" if w["max_ping_gap_s"] is None else f"{w['max_ping_gap_s']:.3f} s"
        out.append(f"| {n} | {'yes' if w['ready'] else 'NO'} | {w['watchdog_pings']} | {gap} | "
                   f"{w['watchdog_sec']:g} s | {'yes' if w['stopping'] else 'NO'} |")
    out += ["", "## Frames per channel", "", "| channel | frames recorded | missing |",
            "| --- | --- | --- |"]
    for n, f in r["frames"].items():
        detail = ", ".join(f"{k} {v}" for k, v in f.items() if not k.startswith("_"))
        out.append(f"| {n} | {f['_recorded']} ({detail}) | {f['_missing']} |")
    out += ["", "## Platform stalls", ""]
    out += [f"- {st['source']}" + (f": {st['ms']:.0f} ms" if st["ms"] is not None else "")
            + (f" at t = {st['t']:.2f} s" if st["t"] is not None else "")
            for st in r["platform_stalls"]] or ["None."]
    out += ["", "## Mode changes", ""]
    for n, d in r["daemons"].items():
        for m in d["mode_changes"]:
            out.append(f"- {n} tick {m['tick']}: {m['from']} → {m['to']} ({m['reason']})")
    for e in r["hil"]["dbw_events"]:
        out.append(f"- drive-by-wire of vehicle {e['vehicle']} at t = {e['t']} s: {e['event']}")
    return "\n".join(out)
