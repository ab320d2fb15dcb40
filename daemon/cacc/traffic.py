"""Other traffic as scenario data: cars that change lanes around the platoon.

A scenario's ``road:`` list names each event's kind, the follower whose radar sees it,
when it starts and how long the lane change takes:

* ``cut_in``: a car moves from the adjacent lane into the gap ahead of follower ``vehicle``.
  When it starts, its rear is ``gap`` m ahead of that follower's front and it drives at the
  follower's speed plus ``rel_speed``, which it keeps.
* ``cut_out``: the leader, follower 1's predecessor, leaves the lane. A car ``gap`` m ahead
  of the leader, at the leader's initial speed plus ``rel_speed``, hidden behind it until then,
  becomes follower 1's target. Only the scripted leader leaves: a follower's own daemon would
  lose its target in the other lane.

And clutter, which the radar sees and must never take for the target:

* ``adjacent``: a car in the next lane, ``lateral`` m beside ours (default one lane to the
  left), its rear ``gap`` m ahead of the follower when it appears, at the follower's speed
  plus ``rel_speed``; it stays in its lane.
* ``roadside``: standing objects beside the road (posts, a guard rail's reflectors), one
  every ``gap`` m from ``gap`` ahead of the follower, ``lateral`` m from our lane's centre
  (default 5 m to the right).
* ``drop``: the radar misses each object for one cycle in ``every`` (objects take their
  turns by ID), as a radar now and then loses a weak reflection.

A lane change moves the car across one lane (``LANE_WIDTH``) with a half-cosine, as lane
changes are usually modelled (smooth lateral speed, zero at both ends). The bench's world
(``cacc_hil.world.road``) emulates what the radar sees of it; the offline simulator has no
traffic. Pure: no I/O, no clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .schema import Checker, Field, non_negative, positive

LANE_WIDTH = 3.5  # m: a motorway lane (EU, US Interstate: 3.5-3.7 m)
ROAD_KINDS = ("cut_in", "cut_out", "adjacent", "roadside", "drop")
CLUTTER = ("adjacent", "roadside", "drop")
GAP_KINDS = ("cut_in", "cut_out", "adjacent", "roadside")  # the kinds that need a gap
DEFAULT_LATERAL = {"adjacent": LANE_WIDTH, "roadside": -5.0}  # m, left positive
TRAFFIC_ID = 100  # the radar's IDs of other cars start here; platoon vehicle k is k + 1

ROAD_SCHEMA: dict[str, Any] = {
    "kind": Field("str", choices=ROAD_KINDS),
    "vehicle": Field("int", default=1, check=lambda v: None if v >= 1 else "must be >= 1"),
    "start": Field("float", check=non_negative),  # s, scenario time
    "duration": Field("float", default=2.0, check=positive),  # s the lane change takes
    "gap": Field("float", nullable=True, default=None, check=positive),  # m (see the kinds)
    "rel_speed": Field("float", default=0.0),  # m/s (see the kinds)
    "length": Field("float", default=4.5, check=positive),  # m, the other car's
    "lateral": Field("float", nullable=True, default=None),  # m left of our lane's centre
    "every": Field("int", default=20, check=lambda v: None if v >= 2 else "must be >= 2"),
}


@dataclass(frozen=True)
class RoadEvent:
    kind: str
    vehicle: int  # the follower whose radar sees the change
    start: float  # s
    duration: float  # s
    gap: float  # m (0 for a drop, which has none)
    rel_speed: float  # m/s
    length: float  # m
    lateral_at: float | None = None  # m, a clutter object's place beside our lane
    every: int = 20  # a drop's cycles per miss

    def lateral(self, t: float) -> float:
        """m the moving car is beside our lane's centre at scenario time ``t``."""
        if self.kind in DEFAULT_LATERAL:
            return DEFAULT_LATERAL[self.kind] if self.lateral_at is None else self.lateral_at
        done = min(max((t - self.start) / self.duration, 0.0), 1.0)
        across = 0.5 * (1.0 - math.cos(math.pi * done))  # 0 -> 1, smooth at both ends
        return LANE_WIDTH * (1.0 - across if self.kind == "cut_in" else across)

    def describe(self) -> str:
        if self.kind == "adjacent":
            return (f"a car in the next lane ({self.lateral(0.0):+g} m) {self.gap:g} m ahead "
                    f"of vehicle {self.vehicle}, {self.rel_speed:+g} m/s, from t = "
                    f"{self.start:g} s")
        if self.kind == "roadside":
            return (f"roadside objects every {self.gap:g} m at {self.lateral(0.0):+g} m, "
                    f"seen by vehicle {self.vehicle} from t = {self.start:g} s")
        if self.kind == "drop":
            return (f"vehicle {self.vehicle}'s radar misses each object one cycle in "
                    f"{self.every}, from t = {self.start:g} s")
        if self.kind == "cut_in":
            return (f"cut-in ahead of vehicle {self.vehicle} at {self.gap:g} m, "
                    f"{self.rel_speed:+g} m/s, t = {self.start:g} s over {self.duration:g} s")
        return (f"cut-out of the leader, a car {self.gap:g} m ahead of it at "
                f"{self.rel_speed:+g} m/s, t = {self.start:g} s over {self.duration:g} s")


def describe_clutter(events: tuple[RoadEvent, ...]) -> str:
    """One line for a scenario's clutter, grouped by kind."""
    cars = [f"{e.lateral(0.0):+g} m ({e.gap:g} m ahead, {e.rel_speed:+g} m/s)"
            for e in events if e.kind == "adjacent"]
    posts = [f"every {e.gap:g} m at {e.lateral(0.0):+g} m" for e in events if e.kind == "roadside"]
    drops = [f"each object missed one cycle in {e.every}" for e in events if e.kind == "drop"]
    parts = ([f"cars in the next lane at {', '.join(cars)}"] if cars else []) \
        + ([f"roadside objects {', '.join(posts)}"] if posts else []) + drops
    first = events[0]
    return (f"clutter for vehicle {first.vehicle} from t = "
            f"{min(e.start for e in events):g} s: {'; '.join(parts)}")


def parse_road(chk: Checker, doc: Any, followers: int) -> tuple[RoadEvent, ...]:
    """The scenario's road events, checked against its platoon."""
    out = []
    for where, v in chk.walk_list(doc, ROAD_SCHEMA, "road"):
        if v["kind"] in GAP_KINDS and v["gap"] is None:
            chk.problem(f"{where}.gap", None, f"a {v['kind']} needs its gap in m")
            continue
        if v["kind"] is None or v["start"] is None:
            continue
        v["lateral_at"] = v.pop("lateral")
        v["gap"] = v["gap"] or 0.0
        ev = RoadEvent(**v)
        if ev.vehicle > followers:
            chk.problem(f"{where}.vehicle", ev.vehicle, f"the scenario has {followers} followers")
        if ev.kind == "cut_out" and ev.vehicle != 1:
            chk.problem(f"{where}.vehicle", ev.vehicle,
                        "a cut-out is the leader's: only follower 1 sees it")
        out.append(ev)
    return tuple(out)
