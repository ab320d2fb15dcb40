"""The monitor's screen as text, from the platoon's view (``cacc.platoon_view``): one row per
vehicle, the string-stability line, a mode change's line, a vehicle's trace. Pure, so that
the terminal UI (``cacc.monitor_app``) only lays it out."""

from __future__ import annotations

import dataclasses

from .modes import Code
from .platoon_view import Cause, ModeChange, PlatoonView, VehicleView

COLUMNS = ("vehicle", "mode", "since s", "reason", "spacing m", "desired m", "gap s",
           "v m/s", "a m/s²", "setpoint", "V2V age ms", "bad", "repeated", "lost",
           "wake p99 ms", "overruns", "trace")
TRACE_WIDTH = 24  # characters of a vehicle's acceleration trace
BARS = "▁▂▃▄▅▆▇█"
# what the trace column shows, in turn (the spacing error needs the vehicle's config)
TRACES = ("acceleration", "spacing", "spacing error")


def _num(x: float | None, fmt: str = ".2f") -> str:
    return "–" if x is None else format(x, fmt)


def vehicle_row(v: VehicleView, now: float, trace: str = TRACES[0]) -> tuple[str, ...]:
    """One vehicle's cells, in COLUMNS' order."""
    bad = sum(sum(c.bad.values()) for c in v.counts.values())
    repeated = sum(c.repeated + c.reordered for c in v.counts.values())
    lost = sum(c.lost for c in v.counts.values())
    age = v.v2v_age(now)
    st = v.status
    mode = "no frames" if not v.counts else "–" if v.mode is None else v.mode.name
    return (v.name, mode,
            _num(None if v.mode_since is None else now - v.mode_since, ".1f"),
            reason(v.code, v.causes),
            _num(v.radar.spacing if v.radar and v.radar.target_valid else None),
            _num(v.desired_spacing()),
            _num(v.time_gap()), _num(v.own.speed if v.own else None),
            _num(v.own.accel if v.own else None),
            _num(v.setpoint.accel_cmd if v.setpoint else None, "+.2f"),
            _num(None if age is None else age * 1000.0, ".0f"), str(bad), str(repeated),
            str(lost), _num(st.wake_lateness_p99 if st else None),
            "–" if st is None else str(st.overrun_count), sparkline(v, trace))


def sparkline(v: VehicleView, trace: str = TRACES[0], width: int = TRACE_WIDTH) -> str:
    """The vehicle's acceleration (or spacing, or spacing error) over the view's window,
    newest right."""
    samples = {"acceleration": v.accel, "spacing": v.spacing, "spacing error": v.error}[trace]
    series = [x for _t, x in samples]
    if not series:
        return ""
    step = max(1, len(series) // width)
    points = series[::step][-width:]
    lo, hi = min(points), max(points)
    span = hi - lo or 1.0
    return "".join(BARS[min(len(BARS) - 1, int((p - lo) / span * len(BARS)))] for p in points)


def ratios_line(view: PlatoonView) -> str:
    cells = [f"{n}: {'–' if r is None else format(r, '.3f')}"
             for n, r in zip(view.channels[1:], view.string_ratios(), strict=True)]
    return (f"‖a_i‖/‖a_i-1‖ over the last {view.window:g} s (– while the one ahead is "
            "steady): " + ", ".join(cells)) if cells else "‖a_i‖/‖a_i-1‖: one vehicle, no ratio"


def reason(code: Code | None, causes: tuple[Cause, ...]) -> str:
    """The daemon's reason code when it sent one, else the status's fault bits."""
    return code.value if code is not None else " ".join(c.value for c in causes) or "–"


def change_line(c: ModeChange, t0: float) -> str:
    old = "–" if c.old is None else c.old.name
    code = f"  {c.code.value}" if c.code is not None else ""
    causes = f" ({' '.join(x.value for x in c.causes)})" if c.causes else ""
    return f"t={c.t - t0:8.2f} s  {c.vehicle}  {old} → {c.new.name}{code}{causes}"


# the vehicle's messages by role: what its daemon reads, and what it sends
ROLES = (("input", ("RADAR_TARGET", "WHEEL_SPEED", "IMU_ACCEL", "V2V_IN", "DRIVER_HMI")),
         ("output", ("ACC_SETPOINT", "V2V_OUT", "CACC_STATUS", "CACC_TICK_STATS",
                     "CACC_MODE_CHANGE")))


def detail_lines(v: VehicleView) -> list[str]:
    """Every decoded signal of the vehicle's newest good frames, grouped by role (as
    ``cantools monitor`` shows a bus, by message), then each message's frame counts."""
    out = []
    for role, names in ROLES:
        for name in names:
            value = v.value(name)
            if value is not None:
                fields = ", ".join(f"{f.name}={getattr(value, f.name)!r}"
                                   for f in dataclasses.fields(value))
                out.append(f"{v.name}: {role} {name}: {fields}")
    for role, name in v.own_roles():  # the car's own frames, through its profile
        signals = v.own_signals(name)
        if signals is not None:
            out.append(f"{v.name}: {role} {name}: "
                       + ", ".join(f"{k}={x:g}" for k, x in signals.items()))
    out += [f"{v.name}: {name}: {c.frames} frames, bad {c.bad or 0}, repeated {c.repeated}, "
            f"reordered {c.reordered}, lost {c.lost}" for name, c in sorted(v.counts.items())]
    return out
