"""When each daemon's setpoints reached its drive-by-wire, against the ticks they are for.

The drive-by-wire acts on a setpoint at the instant it reached the bus (the recording's
timestamp: the relay's, or the kernel's on vcan), and the plant's delayed input changes D
after that. The offline simulation applies tick k's command at exactly k Ts. A daemon sends
the setpoint of the newest tick that has passed when it wakes, so a setpoint's lateness is
its time after that tick: the daemon's wake-up, its tick, the bus (0.2-1.6 ms here).

Where the command moves fast a few milliseconds show: an engagement steps the command by
up to 0.5 m/s^2 a tick, and three such setpoints 6 ms late move the vehicle's acceleration
by about 0.09 m/s^2 (the agreement bound is 0.1). So the report lists the late setpoints,
and a failed agreement names those that came before its worst moment, with their cause.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from cacc_hil.report.tables import LateSetpoint, SetpointTiming

SETPOINT_LATE = 0.003  # s after its tick: twice the slowest normal wake-up, tick and bus
LISTED = 20  # late setpoints kept per channel, the most late
BEFORE_WORST = 0.3  # s before the worst moment's input instant that a late setpoint counts
EARLY = 0.0005  # s: a setpoint stamped this much before a tick is that tick's, on time (the
# wall clock of the stamps and the monotonic one of the ticks are lined up each second)


def lateness(t: np.ndarray, ts: float) -> np.ndarray:
    """Seconds each setpoint at scenario time ``t`` came after the newest tick."""
    return np.asarray(np.mod(t + EARLY, ts) - EARLY)


def channel_timing(t: np.ndarray, ts: float,
                   cause: Callable[[float, float], str]) -> SetpointTiming:
    """One channel's setpoints at scenario times ``t`` (sorted): percentiles of their
    lateness, and the late ones, each with ``cause(t, late)``."""
    if t.size == 0:
        return SetpointTiming(0, None, None, None, 0, [])
    late = lateness(t, ts)
    p50, p99 = np.percentile(late, [50, 99])
    over = np.nonzero(late >= SETPOINT_LATE)[0]
    worst = over[np.argsort(-late[over], kind="stable")][:LISTED]
    return SetpointTiming(
        int(t.size), round(float(p50) * 1000, 3), round(float(p99) * 1000, 3),
        round(float(late.max()) * 1000, 3), int(over.size),
        [LateSetpoint(round(float(t[j]), 4), round(float(late[j]) * 1000, 2),
                      cause(float(t[j]), float(late[j])))
         for j in sorted(worst, key=lambda j: t[j])])


def timing(captures: dict[str, tuple[np.ndarray, np.ndarray]],
           setpoint_id: int | Mapping[str, int],
           scenario_of: Callable[[np.ndarray], np.ndarray], duration: float, ts: float,
           cause: Callable[[float, float], str]) -> dict[str, SetpointTiming]:
    """Per channel, from its capture's (ids, wall stamps): the setpoints (frame
    ``setpoint_id``, or each channel's own) sent while the scenario ran, in scenario seconds
    (``scenario_of`` maps wall stamps to them)."""
    out = {}
    for name, (fids, stamps) in captures.items():
        fid = setpoint_id if isinstance(setpoint_id, int) else setpoint_id[name]
        t = np.sort(scenario_of(stamps[fids == fid]))
        out[name] = channel_timing(t[(t >= 0.0) & (t <= duration)], ts, cause)
    return out


def before_worst(timing_of: SetpointTiming, worst_t: float, delay: float) -> list[str]:
    """The late setpoints that the plant's input had taken in by ``worst_t``, from
    BEFORE_WORST before then, as text."""
    last = worst_t - delay
    return [s.text() for s in timing_of.late if last - BEFORE_WORST <= s.t <= last]
