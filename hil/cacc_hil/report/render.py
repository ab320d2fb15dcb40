"""The bench report as text for the terminal and as markdown for report.md."""

from __future__ import annotations

from cacc.contract import channel_name
from cacc_hil.platform import load
from cacc_hil.report import setpoints
from cacc_hil.report.record import BenchReport
from cacc_hil.report.tables import HilDeadline, LoadSummary, Slip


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
    agree = {a.id: a for a in r.agreement}
    for v in r.metrics.vehicles[1:]:
        d, a = r.daemons[channel_name(v.id)], agree[v.id]
        lines.append(
            f"{v.id:>3} {v.speed_error_l2:>7.3f} {v.speed_error_peak:>7.3f} "
            f"{v.final_spacing_error or 0:>8.3f} {v.min_spacing or 0:>6.2f} "
            f"{a.spacing_max_abs_m:>8.3f}m {a.speed_max_abs_mps:>7.3f}m/s "
            f"{_ms(d.late_p99_ms):>8} {d.overruns if d.overruns is not None else '?':>8}")
    if r.metrics.accel_ratios:
        lines.append("||a_i||/||a_i-1||: " + ", ".join(f"{x.id}: {x.ratio:.3f}"
                                                       for x in r.metrics.accel_ratios))
    hd = r.hil.deadline
    lines.append(f"HIL publication slots: lateness p50 {hd.lateness_p50:.3f} ms, "
                 f"p99 {hd.lateness_p99:.3f} ms, max {hd.lateness_max:.2f} ms, "
                 f"late > 1 ms {hd.late_slots} of {hd.slots}{_in_freezes(hd)}, "
                 f"skipped {hd.skipped_slots}")
    ld = r.load
    if ld:
        lines.append(f"bench CPU during the scenario: {ld.bench_cores:.2f} cores ("
                     + ", ".join(f"{n} {c:.1f} s" for n, c in ld.cpu_seconds.items())
                     + f"); machine busy {ld.machine_busy or 0:.0%}{_stolen(ld.steal)}"
                     + _faults_text(ld.major_faults))
    lines += [stall_line(st) for st in (*r.platform_stalls, *r.overloads)]
    missing = sum(f.missing for f in r.frames.values())
    lines.append(f"frames missing from the recordings: {missing}; DBW events: "
                 f"{len(r.hil.dbw_events)}; processes all exited: "
                 f"{'yes' if r.all_processes_exited else 'NO'}")
    if r.no_plot:
        lines.append(f"no plot: {r.no_plot}")
    return "\n".join(lines)


def _stolen(steal: float | None) -> str:
    """The part of "busy" the hypervisor took (steal: a virtual CPU that wanted to run and
    did not), when there was any: busy counts all time not idle, steal included."""
    return f", {steal:.0%} stolen by the host" if steal is not None and steal >= 0.005 else ""


def _faults_text(faults: dict[str, int]) -> str:
    """The bench's page faults that read from disk, by process, when there were any: each
    stopped its process for the disk's time."""
    if not faults:
        return ""
    return (f"; {sum(faults.values())} page faults read from disk ("
            + ", ".join(f"{n} {k}" for n, k in faults.items()) + ")")


def stall_line(h: Slip) -> str:
    """A severe slip's line in the summary: a platform stall names what the machine did
    (``load.PLATFORM``), any other is a bench failure."""
    if h.cause in load.PLATFORM:
        return (f"PLATFORM STALL ({h.cause}): {slip_text(h)}; the daemons saw a real "
                "input loss, the run does not compare with the simulation")
    return f"{h.cause.upper()}: {slip_text(h)}; a bench failure, not a platform stall"


def slip_text(h: Slip) -> str:
    length = f" for {h.ms:.0f} ms" if h.ms is not None else ""
    ld = h.load
    faults = f", {ld.major_faults} page faults read from disk" if ld and ld.major_faults else ""
    how = (f" (CPUs {ld.busy:.0%} busy{_stolen(ld.steal)}, bench {ld.bench_cores:.2f} cores"
           f"{faults})" if ld else "")
    return f"{h.source}{length} at t = {h.t:.2f} s{how}"


def _setpoint_section(r: BenchReport) -> list[str]:
    out = ["", "## Setpoints at the drive-by-wire", "",
           "When each setpoint reached the bus after its tick (the drive-by-wire acts then; "
           "the simulation at the tick itself).", "",
           f"| channel | setpoints | p50 | p99 | max | ≥ {setpoints.SETPOINT_LATE * 1000:g} ms |",
           "| --- | --- | --- | --- | --- | --- |"]
    for n, d in r.setpoints.items():
        out.append(f"| {n} | {d.setpoints} | {_ms(d.late_p50_ms)} | "
                   f"{_ms(d.late_p99_ms)} | {_ms(d.late_max_ms)} | {d.late_count} |")
    late = [f"- {n}: " + ", ".join(s.text() for s in d.late)
            for n, d in r.setpoints.items() if d.late]
    return out + (["", f"The late ones ({setpoints.LISTED} a channel at most, the most late):",
                   *late] if late else [])


def _ms(x: float | None) -> str:
    return "?" if x is None else f"{x:.3f}ms"


def _engagement_line(r: BenchReport) -> str:
    """The simulation engages each vehicle when its daemon did: say so where it differs."""
    odd = [e for e in r.engagements if e.tick != e.expected or not e.ok]
    if not odd:
        ticks = sorted({e.expected for e in r.engagements})
        return (f"Every daemon engaged at tick {', '.join(map(str, ticks))}, as scripted."
                if ticks else "No follower.")
    return "Engagement (the simulation follows the daemons): " + "; ".join(
        ("" if e.ok else "**") + e.text + ("" if e.ok else "**") for e in odd) + "."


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
    out += [f"- {'**' if h.severe else ''}{h.cause}{'**' if h.severe else ''}: "
            f"{slip_text(h)}" for h in r.hiccups] or ["None."]
    out += _cpu_section(r.load)
    out += _modes_section(r)
    return "\n".join(out)


def _metrics_section(r: BenchReport) -> list[str]:
    out = ["## Metrics (bench)", "",
           "| vehicle | ‖e‖₂ | peak \\|e\\| | final spacing error | min spacing |",
           "| --- | --- | --- | --- | --- |"]
    for v in r.metrics.vehicles[1:]:
        out.append(f"| {v.id} | {v.speed_error_l2:.3f} | {v.speed_error_peak:.3f} | "
                   f"{v.final_spacing_error or 0:.3f} m | {v.min_spacing or 0:.2f} m |")
    ratios = ", ".join(f"{x.id}: {x.ratio:.3f}" for x in r.metrics.string_ratios)
    accel = ", ".join(f"{x.id}: {x.ratio:.3f}" for x in r.metrics.accel_ratios)
    sim = r.simulation_metrics
    sim_ratios = ", ".join(f"{x.id}: {x.ratio:.3f}" for x in sim.string_ratios)
    sim_accel = ", ".join(f"{x.id}: {x.ratio:.3f}" for x in sim.accel_ratios)
    # the simulation has no faults and no traffic: beside a disturbed run, the undisturbed one
    return [*out, "", f"String-stability ratios: ‖e_i‖/‖e_{{i-1}}‖ {ratios or '–'}; "
                      f"‖a_i‖/‖a_{{i-1}}‖ {accel or '–'}", "",
            f"The same, offline (no faults, no traffic): ‖e_i‖/‖e_{{i-1}}‖ "
            f"{sim_ratios or '–'}; ‖a_i‖/‖a_{{i-1}}‖ {sim_accel or '–'}"]


def _agreement_section(r: BenchReport) -> list[str]:
    out = ["", "## Agreement with the offline simulation", "",
           "| vehicle | max \\|Δs\\| | max \\|Δv\\| | max \\|Δa\\| |",
           "| --- | --- | --- | --- |"]
    return out + [f"| {a.id} | {a.spacing_max_abs_m:.4f} m | "
                  f"{a.speed_max_abs_mps:.4f} m/s | {a.accel_max_abs_mps2:.4f} m/s² |"
                  for a in r.agreement]


def _tick_section(r: BenchReport) -> list[str]:
    out = ["", "## Tick statistics", "",
           "| node | wake p50 | wake p99 | wake max | compute p99 | overruns |",
           "| --- | --- | --- | --- | --- | --- |"]
    for n, d in r.daemons.items():
        out.append(f"| caccd {n} | {_ms(d.late_p50_ms)} | {_ms(d.late_p99_ms)} | "
                   f"{_ms(d.late_max_ms)} | {_ms(d.compute_p99_ms)} | {d.overruns} |")
    hd = r.hil.deadline
    out.append(f"| HIL (publication slots) | {hd.lateness_p50:.3f}ms | "
               f"{hd.lateness_p99:.3f}ms | {hd.lateness_max:.3f}ms | "
               f"{hd.compute_p99:.3f}ms | {hd.skipped_slots} |")
    return out


def _sd_notify_section(r: BenchReport) -> list[str]:
    out = ["", "## sd_notify (as systemd would see it)", "",
           "| daemon | READY | watchdog pings | largest gap | WatchdogSec | STOPPING |",
           "| --- | --- | --- | --- | --- | --- |"]
    for n, w in r.sd_notify.items():
        gap = "–" if w.max_ping_gap_s is None else f"{w.max_ping_gap_s:.3f} s"
        out.append(f"| {n} | {'yes' if w.ready else 'NO'} | {w.watchdog_pings} | {gap} | "
                   f"{w.watchdog_sec:g} s | {'yes' if w.stopping else 'NO'} |")
    return out


def _frames_section(r: BenchReport) -> list[str]:
    out = ["", "## Frames per channel", "", "| channel | frames recorded | missing |",
           "| --- | --- | --- |"]
    for n, f in r.frames.items():
        detail = ", ".join(f"{k} {v}" for k, v in f.counts.items())
        out.append(f"| {n} | {f.recorded} ({detail}) | {f.missing} |")
    return out


def _cpu_section(ld: LoadSummary | None) -> list[str]:
    if not ld:
        return []
    out = ["", "## CPU during the scenario", "", "| process | CPU s | share of a core |",
           "| --- | --- | --- |"]
    out += [f"| {n} | {c:.2f} | {c / ld.seconds:.1%} |" for n, c in ld.cpu_seconds.items()]
    pressure = f", CPU pressure {ld.pressure:.0%}" if ld.pressure is not None else ""
    busy = "?" if ld.machine_busy is None else f"{ld.machine_busy:.0%}"
    return [*out, f"| **bench** | {sum(ld.cpu_seconds.values()):.2f} | "
                  f"{ld.bench_cores:.1%} |", "",
                  f"Machine: CPUs {busy} busy{_stolen(ld.steal)}{pressure}."]


def _modes_section(r: BenchReport) -> list[str]:
    out = ["", "## Mode changes", ""]
    for n, d in r.daemons.items():
        out += [f"- {n} tick {m.tick}: {m.previous} → {m.to} ({m.reason})"
                for m in d.mode_changes]
    return out + [f"- drive-by-wire of vehicle {e.vehicle} at t = {e.t} s: {e.event}"
                  for e in r.hil.dbw_events]


def _in_freezes(hd: HilDeadline) -> str:
    n = hd.late_in_freezes
    return "" if n is None or not hd.late_slots else f" ({n} across a machine freeze)"
