"""What a bench run of the reference scenarios must show, wherever it runs.

The native bench tests and the real-SocketCAN stage (in a VM, or on a machine with vcan)
apply the same checks, so "passes on vcan" means the same as "passes on the bench".
Each check returns the problems found; an empty list is a pass.

Measured on 2 cores with the event-driven HIL: paper-5 agrees with the offline simulation
within 3 mm of spacing, 2 mm/s of speed and 0.014 m/s^2 of acceleration (one beside a busy
process too), and its summary metrics to 0.001; the bounds allow three times that or more.
(The fixed-step HIL agreed to 2.4 cm, 0.036 m/s and 0.25 m/s^2.)
"""

from __future__ import annotations

import numpy as np

from cacc.contract import channel_name
from cacc_hil.report import setpoints
from cacc_hil.report.parse import load_bench
from cacc_hil.report.record import BenchReport
from cacc_hil.report.tables import Agreement
from cacc_hil.run import BenchRun
from cacc_hil.world import dbw

SPACING_BOUND = 0.01  # m, bench against the offline simulation
SPEED_BOUND = 0.01  # m/s
# m/s^2: at the jerk-limited onset (50 m/s^3) a millisecond more actuation latency is worth
# 0.05 m/s^2 (natively 0.013 was seen, in the 8x slow-motion VM 0.043 with the setpoints
# timed by their kernel timestamps, 0.106-0.185 without; the fixed-step HIL 0.25)
ACCEL_BOUND = 0.1
METRIC_BOUND = 0.005  # on ||e_i||_2 and ||a_i|| / ||a_i-1||
PAPER5_SPEED = 9.0  # m/s, the leader's speed in paper-5
FINAL_SPEED_TOL = 0.02  # m/s
FINAL_SPACING_TOL = 0.05  # m
EXPERIMENT2_OVERSHOOT = 0.03 * 1.5  # m/s: 3 % of the 1.5 m/s step, as the simulator allows
MIN_SETPOINTS_PER_S = 80  # of 100 Hz, pre-roll aside


def processes(run: BenchRun, report: BenchReport) -> list[str]:
    problems = []
    for p in run.procs:
        if p.exit_code != 0 or p.killed:
            problems.append(f"{p.name}: exit code {p.exit_code}"
                            + (" (killed after SIGTERM grace)" if p.killed else ""))
    for n, w in report.sd_notify.items():
        if not w.ready or not w.stopping:
            problems.append(f"caccd {n}: sd_notify READY={w.ready} STOPPING={w.stopping}")
        gap = w.max_ping_gap_s
        if gap is None or gap >= w.watchdog_sec:
            problems.append(f"caccd {n}: largest watchdog ping gap {gap} s, "
                            f"WatchdogSec {w.watchdog_sec} s")
    return problems


def frames(report: BenchReport) -> list[str]:
    need = MIN_SETPOINTS_PER_S * report.metrics.duration
    out = []
    for name, f in report.frames.items():
        if f.missing:
            out.append(f"{name}: {f.missing} frames sent but not recorded")
        # the setpoints wherever the vehicle's profile puts them (ours, or the car's request)
        timing = report.setpoints.get(name)
        got = timing.setpoints if timing is not None else f.counts.get("ACC_SETPOINT", 0)
        if got < need:
            out.append(f"{name}: {got} setpoints, expected > {need:g}")
    return out


def _late_before(report: BenchReport, a: Agreement) -> str:
    """Where the acceleration differed most, and which of the vehicle's setpoints had
    reached its drive-by-wire late before then (the plant took them in a delay later)."""
    timing = report.setpoints.get(channel_name(a.id))
    where = f"; |da| largest at t = {a.accel_worst_t:.2f} s"
    if timing is None:
        return where
    late = setpoints.before_worst(timing, a.accel_worst_t, a.input_delay_s)
    return where + (f", setpoints late before it: {', '.join(late)}" if late else
                    f", no setpoint {setpoints.SETPOINT_LATE * 1000:g} ms late or more "
                    "before it")


def agreement(report: BenchReport) -> list[str]:
    """The trajectories and the summary metrics, bench against the offline simulation."""
    out = [f"vehicle {a.id}: bench differs from the simulation by "
           f"{a.spacing_max_abs_m:.4f} m / {a.speed_max_abs_mps:.4f} m/s / "
           f"{a.accel_max_abs_mps2:.4f} m/s^2 (bounds {SPACING_BOUND} m / {SPEED_BOUND} "
           f"m/s / {ACCEL_BOUND} m/s^2){_late_before(report, a)}"
           for a in report.agreement
           if not (a.spacing_max_abs_m < SPACING_BOUND
                   and a.speed_max_abs_mps < SPEED_BOUND
                   and a.accel_max_abs_mps2 < ACCEL_BOUND)]
    bench, sim = report.metrics, report.simulation_metrics
    pairs = [(f"||e_{b.id}||_2", b.speed_error_l2, s.speed_error_l2)
             for b, s in zip(bench.vehicles[1:], sim.vehicles[1:], strict=True)]
    # by vehicle: a ratio exists only where the predecessor moved (a follower that never
    # engaged stands still on the bench and leaves its successor's ratio out)
    ratios = {r.id: r.ratio for r in bench.accel_ratios}
    sims = {r.id: r.ratio for r in sim.accel_ratios}
    out += [f"||a_{i}||/||a_{i - 1}||: bench {_ratio(ratios.get(i))}, simulation "
            f"{_ratio(sims.get(i))} (its predecessor stood still in one of them)"
            for i in sorted(ratios.keys() ^ sims.keys())]
    pairs += [(f"||a_{i}||/||a_{i - 1}||", ratios[i], sims[i])
              for i in sorted(ratios.keys() & sims.keys())]
    return out + [f"{name}: bench {b:.4f}, simulation {s:.4f} (bound {METRIC_BOUND})"
                  for name, b, s in pairs if abs(b - s) >= METRIC_BOUND]


def _ratio(x: float | None) -> str:
    return "none" if x is None else f"{x:.4f}"


def overloads(report: BenchReport) -> list[str]:
    """A bench that starved its own daemons, or was starved, has failed: not a stall."""
    return [f"{h.cause}: {h.source} at t = {h.t:.2f} s" for h in report.overloads]


def engaged_in_cacc(report: BenchReport) -> list[str]:
    """Every daemon went STANDBY then CACC and stayed there, and engaged at the expected
    tick, or a tick later where its engage frame reached the bus too late for that one."""
    out = []
    for name, d in report.daemons.items():
        modes = [m.to for m in d.mode_changes]
        if modes[:2] != ["STANDBY", "CACC"] or {"SAFE_STOP", "ACC_FALLBACK"} & set(modes):
            out.append(f"{name}: mode sequence {modes}")
    return out + [e.text for e in report.engagements if not e.ok]


def drive_by_wire(report: BenchReport) -> list[str]:
    """A reference run's actuators never fall back: each fallback is named with its code."""
    return [f"vehicle {e.vehicle}: drive-by-wire {e.code} at t = {e.t:.3f} s ({e.event})"
            for e in report.hil.dbw_events if e.code in dbw.FALLBACKS]


def paper5(run: BenchRun, report: BenchReport) -> list[str]:
    bench = load_bench(run)
    out = []
    dv = np.abs(bench.v[-1] - PAPER5_SPEED)
    if not np.all(dv < FINAL_SPEED_TOL):
        out.append(f"final speeds {np.round(bench.v[-1], 3).tolist()}, expected "
                   f"{PAPER5_SPEED} +- {FINAL_SPEED_TOL}")
    for v in report.metrics.vehicles[1:]:
        if v.final_spacing_error is None or abs(v.final_spacing_error) >= FINAL_SPACING_TOL:
            out.append(f"vehicle {v.id}: final spacing error {v.final_spacing_error} m")
    for r in report.metrics.accel_ratios:
        if r.ratio >= 1.0:
            out.append(f"vehicle {r.id}: |a_i|/|a_i-1| = {r.ratio:.3f} (string-unstable)")
    return out + agreement(report) + engaged_in_cacc(report) + drive_by_wire(report)


def experiment2(run: BenchRun, report: BenchReport) -> list[str]:
    bench = load_bench(run)
    v0, v1 = bench.v[:, 0], bench.v[:, 1]
    out = []
    if v1.max() - v0.max() > EXPERIMENT2_OVERSHOOT:
        out.append(f"overshoot {v1.max() - v0.max():.3f} m/s > {EXPERIMENT2_OVERSHOOT} m/s")
    if abs(v1[-1] - v0[-1]) >= FINAL_SPEED_TOL:  # 3 m/s at the end of the full scenario
        out.append(f"final speed {v1[-1]:.3f} m/s, expected the leader's {v0[-1]:.3f}")
    return out + agreement(report) + engaged_in_cacc(report) + drive_by_wire(report)


SCENARIO_CHECKS = {"paper-5": paper5, "experiment-2": experiment2}


def check(run: BenchRun, report: BenchReport) -> list[str]:
    """Every problem of a reference-scenario run: its own checks, processes and frames."""
    own = SCENARIO_CHECKS[run.scenario.name](run, report)
    return own + processes(run, report) + frames(report) + overloads(report)
