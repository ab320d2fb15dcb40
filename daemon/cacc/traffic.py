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
ROAD_KINDS = ("cut_in", "cut_out")
TRAFFIC_ID = 100  # the radar's IDs of other cars start here; platoon vehicle k is k + 1

ROAD_SCHEMA: dict[str, Any] = {
    "kind": Field("str", choices=ROAD_KINDS),
    "vehicle": Field("int", default=1, check=lambda v: None if v >= 1 else "must be >= 1"),
    "start": Field("float", check=non_negative),  # s, scenario time
    "duration": Field("float", default=2.0, check=positive),  # s the lane change takes
    "gap": Field("float", check=positive),  # m, bumper to bumper (see the kinds)
    "rel_speed": Field("float", default=0.0),  # m/s (see the kinds)
    "length": Field("float", default=4.5, check=positive),  # m, the other car's
}


@dataclass(frozen=True)
class RoadEvent:
    kind: str
    vehicle: int  # the follower whose radar sees the change
    start: float  # s
    duration: float  # s
    gap: float  # m
    rel_speed: float  # m/s
    length: float  # m

    def lateral(self, t: float) -> float:
        """m the moving car is beside our lane's centre at scenario time ``t``."""
        done = min(max((t - self.start) / self.duration, 0.0), 1.0)
        across = 0.5 * (1.0 - math.cos(math.pi * done))  # 0 -> 1, smooth at both ends
        return LANE_WIDTH * (1.0 - across if self.kind == "cut_in" else across)

    def describe(self) -> str:
        if self.kind == "cut_in":
            return (f"cut-in ahead of vehicle {self.vehicle} at {self.gap:g} m, "
                    f"{self.rel_speed:+g} m/s, t = {self.start:g} s over {self.duration:g} s")
        return (f"cut-out of the leader, a car {self.gap:g} m ahead of it at "
                f"{self.rel_speed:+g} m/s, t = {self.start:g} s over {self.duration:g} s")


def parse_road(chk: Checker, doc: Any, followers: int) -> tuple[RoadEvent, ...]:
    """The scenario's road events, checked against its platoon."""
    if doc is None:
        return ()
    if not isinstance(doc, list):
        chk.problem("road", doc, "must be a list")
        return ()
    out = []
    for n, item in enumerate(doc):
        where = f"road[{n}]"
        v = chk.walk(item, ROAD_SCHEMA, f"{where}.")
        if v["kind"] is None or v["start"] is None or v["gap"] is None:
            continue
        ev = RoadEvent(**v)
        if ev.vehicle > followers:
            chk.problem(f"{where}.vehicle", ev.vehicle, f"the scenario has {followers} followers")
        if ev.kind == "cut_out" and ev.vehicle != 1:
            chk.problem(f"{where}.vehicle", ev.vehicle,
                        "a cut-out is the leader's: only follower 1 sees it")
        out.append(ev)
    return tuple(out)
