"""Timing forensics: the slips of a bench run (gaps in a channel's frames, late HIL slots,
bursts of missed ticks), their causes, and the timeouts and fallbacks they explain. The
terms are ``cacc_hil.platform``'s."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from cacc.contract import Codec
from cacc.faults import PROCESS_KINDS
from cacc.modes import INPUT_OF, TIMEOUTS, Code
from cacc_hil.hil_records import DbwEvent, Stall, events_of
from cacc_hil.platform import load
from cacc_hil.platform.clockmap import ClockMap
from cacc_hil.report.parse import capture_index, clock_map
from cacc_hil.report.tables import DaemonLog, MissedTicks, OverrunAt, Slip, SlipLoad
from cacc_hil.run import BenchRun
from cacc_hil.world import dbw

PLATFORM_STALL = 0.035  # s: a gap this long pushes a 10 ms input past a 50 ms timeout
HICCUP_GAP = 0.025  # s: sensor gap that, with delivery delays, can add up to a timeout
HICCUP_LATE = 15.0  # ms a HIL publication slot went out late, ditto
HICCUP_TICKS = 4  # daemon ticks missed at once that are worth a look
COINCIDENT = 0.3  # s: a timeout this close to a hiccup is the hiccup's doing


def hiccups(run: BenchRun, daemons: dict[str, DaemonLog],
            dbw_events: Sequence[DbwEvent] = ()) -> list[Slip]:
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
    slips = []
    for h in _frame_gaps(run, cm) + _hil_late(run) + _daemon_bursts(run, daemons, cm):
        cause, w = load.cause(run.load, cm.to_wall(h.t), run.freezes,
                              before=load.WINDOW_BEFORE * k, after=load.WINDOW_AFTER * k)
        slips.append(dataclasses.replace(h, cause=cause, load=None if w is None else SlipLoad(
            round(w.busy, 2), None if w.pressure is None else round(w.pressure, 2),
            round(w.bench, 2), round(w.steal, 2), w.faults)))
    timeouts = (_coincident_timeouts(run, daemons, cm, slips)
                + _coincident_fallbacks(run, dbw_events, slips))
    return sorted(slips + timeouts, key=lambda h: h.t)


def platform_stalls(run: BenchRun, daemons: dict[str, DaemonLog],
                    dbw_events: Sequence[DbwEvent] = ()) -> list[Slip]:
    """Severe slips the bench cannot cause (the machine ran nothing, or the host took the
    CPUs): the daemons' inputs really went missing, but not through the bench, and the run
    no longer compares with the simulation."""
    return severe(hiccups(run, daemons, dbw_events))[0]


def severe(slips: list[Slip]) -> tuple[list[Slip], list[Slip]]:
    """The severe slips, as (platform stalls, overloads): a cause in ``load.PLATFORM``, or
    any other."""
    bad = [h for h in slips if h.severe]
    return ([h for h in bad if h.cause in load.PLATFORM],
            [h for h in bad if h.cause not in load.PLATFORM])


# the recorded frames whose gaps are slips: the daemon's radar input and its setpoints, the
# drive-by-wire's input (both 10 ms cycles against 50 ms timeouts)
_GAP_FRAMES = {"RADAR_TARGET": ("sensor frames", "radar"), "ACC_SETPOINT": ("setpoints",
                                                                           "setpoint")}


def _frame_gaps(run: BenchRun, cm: ClockMap) -> list[Slip]:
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
             injected: list[tuple[float, float]]) -> list[Slip]:
    if stamps.size < 2:
        return []
    gaps = np.diff(stamps) / cm.time_scale
    out = []
    for j in np.nonzero(gaps >= HICCUP_GAP)[0]:
        t = cm.to_scenario(float(stamps[j]))
        if _within(injected, t):
            continue  # the gap a fault made on purpose
        out.append(Slip(source, round(t, 3), round(float(gaps[j]) * 1000, 1),
                        bool(gaps[j] >= PLATFORM_STALL)))
    return out


def _hil_late(run: BenchRun) -> list[Slip]:
    return [Slip("HIL publication", stall.t, stall.ms, stall.ms >= PLATFORM_STALL * 1000)
            for stall in events_of(run.hil_events, Stall) if stall.ms >= HICCUP_LATE]


def _daemon_bursts(run: BenchRun, daemons: dict[str, DaemonLog], cm: ClockMap) -> list[Slip]:
    ts = run.scenario.ts
    stopped = {run.names[f.vehicle - 1] for f in run.scenario.faults if f.kind == "sigstop"}
    out = []
    for name, d in daemons.items():
        for o in d.overruns_at:
            if name in stopped or o.missed < HICCUP_TICKS or o.wall < cm.t0:
                continue
            ms = o.missed * ts * 1000
            out.append(Slip(f"caccd {name} missed {o.missed} ticks",
                            round(cm.to_scenario(o.wall), 3), round(ms, 1),
                            ms >= PLATFORM_STALL * 1000))
    return out


def missed_ticks(run: BenchRun, overruns: list[OverrunAt]) -> list[MissedTicks]:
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
        t = cm.to_scenario(o.wall)
        if not 0.0 <= t <= run.scenario.duration:
            continue
        why, _ = load.cause(run.load, o.wall, run.freezes,
                            before=(o.missed + 2) * ts * k, after=0.0)
        out.append(MissedTicks(round(t, 3), o.missed, why))
    return out


def _coincident_timeouts(run: BenchRun, daemons: dict[str, DaemonLog], cm: ClockMap,
                         slips: list[Slip]) -> list[Slip]:
    """Input timeouts in the run that a fault did not cause, next to a slip: the slip's
    doing, so they share its cause."""
    by_input = {w: _injected_windows(run, w) for w in (*_STARVES.values(), "tick loop")}
    out = []
    for name, d in daemons.items():
        for m in d.mode_changes:
            if m.code not in TIMEOUTS or m.wall is None:
                continue
            t = cm.to_scenario(m.wall)
            starved = INPUT_OF.get(Code(m.code), "")
            if _within(by_input.get(starved, {}).get(name, []), t):
                continue
            out += _beside_slip(f"caccd {name}: {m.reason}", round(t, 3), slips)
    return out


def _beside_slip(source: str, t: float, slips: list[Slip]) -> list[Slip]:
    """A timeout at scenario time ``t`` as a severe slip with the cause of the slip nearest
    to it within COINCIDENT; none if no slip is that near."""
    near = [h for h in slips if abs(t - h.t) <= COINCIDENT]
    if not near:
        return []
    h = min(near, key=lambda h: abs(t - h.t))
    return [Slip(f"{source} during a slip", t, None, True, h.cause, h.load)]


def _coincident_fallbacks(run: BenchRun, dbw_events: Sequence[DbwEvent],
                          slips: list[Slip]) -> list[Slip]:
    """Drive-by-wire fallbacks that no fault caused, next to a slip: the actuator ECU's own
    timeout (its setpoints came too late or not at all), so they share the slip's cause."""
    injected = _injected_windows(run, "setpoint")
    out = []
    for e in dbw_events:
        name = run.names[e.vehicle - 1]
        if e.code in dbw.FALLBACKS and not _within(injected.get(name, []), e.t):
            out += _beside_slip(f"drive-by-wire {name}: {e.event}", e.t, slips)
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
