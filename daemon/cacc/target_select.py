"""In-path target selection: of the objects a radar reports, the vehicle ahead in our lane.

The lane is a window of ``half_width`` either side of our predicted path. With a yaw rate
mapped the path curves (curvature yaw rate / speed, the path's lateral offset at distance x
is curvature x^2 / 2, as openpilot's radard and most ACC stacks approximate it); without one
it is straight. Oncoming objects are never targets; stationary ones are not above
``stationary_above``, where a standing object ahead is far more often a sign, a bridge or
a parked car than a vehicle in our lane (ISO 15622 does not require ACC to respond to
stationary objects).

The choice keeps to its target: the target stays while it is inside the window widened by
``hysteresis``, and a nearer object must be inside the narrow window for ``confirm``
cycles in a row before it takes over, so an object at the window's edge or a ghost
reflection for one cycle never makes the choice flicker. A target that is gone, has left
the wide window or may no longer be a target is replaced at once by the nearest object in
the narrow window, if there is one. A radar now and then misses an object for a cycle:
a target missing from the list is held (``coast`` cycles at most, at its last spacing and
speed) unless an object in the narrow window is nearer, so one lost frame is not a target
change. Pure: objects in, the choice out.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from .objects import Motion, RadarObject

LANE_HALF_WIDTH = 1.75  # m: half a 3.5 m motorway lane (EU, US Interstate: 3.5-3.7 m)


@dataclass(frozen=True)
class InPath:
    half_width: float = LANE_HALF_WIDTH  # m either side of the path
    hysteresis: float = 0.5  # m the window widens for the current target
    confirm: int = 3  # cycles a nearer object must be in the window before it takes over
    stationary_above: float = 5.0  # m/s of own speed above which standing objects are not targets
    curve_min_speed: float = 2.0  # m/s below which the yaw rate says nothing of the path
    behind_bumper: float = 0.0  # m the sensor sits behind our front bumper
    left_of_axis: float = 0.0  # m the sensor sits left of our centre line
    coast: int = 0  # cycles a target missing from the list is held before it is gone


@dataclass(frozen=True)
class Choice:
    """The selection's state between cycles (the target, a nearer object waiting for
    its confirmation and for how many cycles), and what it gives this cycle."""

    target: int | None = None
    candidate: int | None = None
    seen: int = 0
    spacing: float = 0.0  # m, bumper to the target's rear
    rel_speed: float = 0.0  # m/s, the target's minus ours
    changed: bool = False  # the target is another object than last cycle's
    missing: int = 0  # cycles the target has been held while missing from the list


def path_offset(x: float, speed: float, yaw_rate: float, p: InPath) -> float:
    """m left of our centre line that our path is at x m ahead."""
    if speed < p.curve_min_speed:
        return 0.0
    return 0.5 * (yaw_rate / speed) * x * x


def off_path(o: RadarObject, speed: float, yaw_rate: float, p: InPath) -> float:
    """m the object is beside our path, either side."""
    return abs(o.lat_dist + p.left_of_axis - path_offset(o.long_dist, speed, yaw_rate, p))


def may_be_target(o: RadarObject, speed: float, p: InPath) -> bool:
    if o.long_dist <= 0.0 or o.motion is Motion.ONCOMING:
        return False
    return not (o.motion is Motion.STATIONARY and speed > p.stationary_above)


def select(objects: Sequence[RadarObject], last: Choice, speed: float, yaw_rate: float,
           p: InPath) -> Choice:
    """This cycle's choice from its objects and the last cycle's choice."""
    usable = [o for o in objects if may_be_target(o, speed, p)]
    inside = [o for o in usable if off_path(o, speed, yaw_rate, p) <= p.half_width]
    nearest = min(inside, key=lambda o: o.long_dist, default=None)
    kept = next((o for o in usable if o.id == last.target
                 and off_path(o, speed, yaw_rate, p) <= p.half_width + p.hysteresis), None)
    if kept is None:
        if last.target is not None and last.missing < p.coast \
                and all(o.id != last.target for o in objects) \
                and (nearest is None or nearest.long_dist - p.behind_bumper >= last.spacing):
            return Choice(last.target, None, 0, last.spacing, last.rel_speed,
                          missing=last.missing + 1)
        return _chosen(nearest, last, p)
    if nearest is None or nearest.id == kept.id or nearest.long_dist >= kept.long_dist:
        return _chosen(kept, last, p)
    seen = last.seen + 1 if last.candidate == nearest.id else 1
    if seen >= p.confirm:
        return _chosen(nearest, last, p)
    return _chosen(kept, last, p, candidate=nearest.id, seen=seen)


def _chosen(o: RadarObject | None, last: Choice, p: InPath, candidate: int | None = None,
            seen: int = 0) -> Choice:
    if o is None:
        return Choice(changed=last.target is not None)
    return Choice(o.id, candidate, seen, o.long_dist - p.behind_bumper, o.rel_speed,
                  changed=o.id != last.target)
