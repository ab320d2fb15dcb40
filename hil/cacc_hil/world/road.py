"""The road around the platoon: what each follower's radar sees when cars change lanes.

Without traffic a follower's radar sees its predecessor, as it always did. A scenario's
``road:`` events (``cacc.traffic``) add cars: a car cutting in ahead of a follower, or a
car ahead of the leader that follower 1 sees once the leader leaves the lane. Each
follower's radar then reports objects (ours are numbered vehicle index + 1, other cars from
``TRAFFIC_ID``), and the radar's own in-path selection picks the one it reports as its
single target, with the same window and hysteresis a daemon applies to an object list
(``cacc.target_select``); a follower with an object radar gets the list itself. Clutter
(``adjacent``, ``roadside``) adds objects the selection must never take, and a ``drop``
makes the radar miss each object one cycle in ``every``. ``ahead`` gives the true gap to
whatever is in the lane, for the run's spacing. Pure: the plant's state and the scenario
time in, objects out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from cacc.objects import Motion, RadarObject
from cacc.plant import Array
from cacc.target_select import Choice, InPath, select
from cacc.traffic import TRAFFIC_ID, RoadEvent

# the emulated radar's own selection: a lane's window, straight road, a missed cycle held
IN_PATH = InPath(coast=2)
RADAR_RANGE = 160.0  # m an emulated radar sees ahead (ARS408 far range: 250 m)
ROADSIDE_ID = TRAFFIC_ID + 50  # roadside objects' IDs from here, ROADSIDE_IDS of them
ROADSIDE_IDS = 100  # shared out among the roadside events (8-bit IDs: 150..249)


@dataclass
class _Car:
    """Another car: its front at ``front`` m at scenario time ``at``, at ``speed`` m/s."""

    event: RoadEvent
    id: int
    front: float | None = None  # None: not on the road yet
    at: float = 0.0
    speed: float = 0.0

    def x(self, t: float) -> float:
        assert self.front is not None
        return self.front + self.speed * (t - self.at)


class Road:
    def __init__(self, events: tuple[RoadEvent, ...], lengths: Array) -> None:
        self.lengths = lengths
        self.cars = [_Car(ev, TRAFFIC_ID + n) for n, ev in enumerate(events)]
        self.cars = [c for c in self.cars if c.event.kind in ("cut_in", "cut_out", "adjacent")]
        self.roadside = [ev for ev in events if ev.kind == "roadside"]
        self.drops = [ev for ev in events if ev.kind == "drop"]
        self.choice: dict[int, Choice] = {}  # follower -> its radar's selection
        self.cycle: dict[int, int] = {}  # follower -> its radar's cycles so far
        self.posts_from: dict[int, float] = {}  # roadside event -> its first object's x
        self.sees = {ev.vehicle for ev in events}  # the followers whose radar sees traffic

    def place(self, state: Array, t: float) -> None:
        """Put each car on the road once its event starts: a cut-in's ``gap`` ahead of its
        follower at that moment, a cut-out's car ``gap`` ahead of the leader at t = 0."""
        for car in self.cars:
            ev = car.event
            if car.front is not None:
                continue
            if ev.kind in ("cut_in", "adjacent") and t >= ev.start:
                i = ev.vehicle
                car.front = float(state[i, 0]) + ev.gap + ev.length
                car.at, car.speed = t, float(state[i, 1]) + ev.rel_speed
            elif ev.kind == "cut_out":
                car.front = float(state[0, 0]) + ev.gap + ev.length
                car.at, car.speed = t, float(state[0, 1]) + ev.rel_speed
        for n, ev in enumerate(self.roadside):
            if n not in self.posts_from and t >= ev.start:
                self.posts_from[n] = float(state[ev.vehicle, 0]) + ev.gap

    def objects(self, i: int, state: Array, t: float) -> list[RadarObject]:
        """What follower i's radar sees: its predecessor and the cars of its events."""
        ahead = i - 1
        lat = next((c.event.lateral(t) for c in self.cars
                    if c.event.kind == "cut_out" and c.event.vehicle == i), 0.0)
        out = [RadarObject(ahead + 1, float(state[ahead, 0] - self.lengths[ahead] - state[i, 0]),
                           lat, float(state[ahead, 1] - state[i, 1]), 0.0, Motion.MOVING)]
        for car in self.cars:
            ev = car.event
            if ev.vehicle != i or car.front is None:
                continue
            out.append(RadarObject(car.id, car.x(t) - ev.length - float(state[i, 0]),
                                   ev.lateral(t) if ev.kind != "cut_out" else 0.0,
                                   car.speed - float(state[i, 1]), 0.0, Motion.MOVING))
        out += self._posts(i, state)
        return [o for o in out if 0.0 < o.long_dist <= RADAR_RANGE]

    def _posts(self, i: int, state: Array) -> list[RadarObject]:
        """The roadside objects follower i's radar has in range."""
        out = []
        x, v = float(state[i, 0]), float(state[i, 1])
        span = ROADSIDE_IDS // max(1, len(self.roadside))  # each event's own block of IDs
        for n, ev in enumerate(self.roadside):
            if ev.vehicle != i or n not in self.posts_from:
                continue
            first = self.posts_from[n]
            k = max(0, math.ceil((x - first) / ev.gap))
            while (d := first + k * ev.gap - x) <= RADAR_RANGE:
                if d > 0.0:
                    out.append(RadarObject(ROADSIDE_ID + n * span + k % span, d,
                                           ev.lateral(0.0), -v, 0.0, Motion.STATIONARY))
                k += 1
        return out

    def seen(self, i: int, state: Array, t: float) -> list[RadarObject]:
        """What follower i's radar reports this cycle: its objects, less those a drop makes
        it miss (each object's turn comes one cycle in ``every``, by its ID)."""
        n = self.cycle[i] = self.cycle.get(i, -1) + 1
        objs = self.objects(i, state, t)
        for ev in self.drops:
            if ev.vehicle == i and t >= ev.start:
                objs = [o for o in objs if (n + o.id) % ev.every]
        return objs

    def target(self, i: int, state: Array, t: float) -> Choice:
        """Follower i's radar's single target this cycle (its selection carried on)."""
        choice = select(self.seen(i, state, t), self.choice.get(i, Choice()),
                        float(state[i, 1]), 0.0, IN_PATH)
        self.choice[i] = choice
        return choice

    def ahead(self, i: int, state: Array, t: float) -> tuple[float, int]:
        """The true gap to the nearest object in follower i's lane, and its ID (the
        predecessor's gap while nothing is in the lane, as a run without traffic has it)."""
        objs = self.objects(i, state, t)
        # standing objects are the road's (a gantry over the lane, a guard rail): not ahead
        inside = [o for o in objs if abs(o.lat_dist) <= IN_PATH.half_width
                  and o.motion is not Motion.STATIONARY]
        if not inside:  # nothing ahead in the lane (or a collision): the predecessor's gap
            return float(state[i - 1, 0] - self.lengths[i - 1] - state[i, 0]), i
        o = min(inside, key=lambda o: o.long_dist)
        return o.long_dist, o.id
