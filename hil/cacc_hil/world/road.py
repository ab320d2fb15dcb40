"""The road around the platoon: what each follower's radar sees when cars change lanes.

Without traffic a follower's radar sees its predecessor, as it always did. A scenario's
``road:`` events (``cacc.traffic``) add cars: a car cutting in ahead of a follower, or a
car ahead of the leader that follower 1 sees once the leader leaves the lane. Each
follower's radar then reports objects (ours are numbered vehicle index + 1, other cars from
``TRAFFIC_ID``), and the radar's own in-path selection picks the one it reports as its
single target, with the same window and hysteresis a daemon applies to an object list
(``cacc.target_select``). ``ahead`` gives the true gap to whatever is in the lane, for
the run's spacing. Pure: the plant's state and the scenario time in, objects out.
"""

from __future__ import annotations

from dataclasses import dataclass

from cacc.objects import Motion, RadarObject
from cacc.plant import Array
from cacc.target_select import Choice, InPath, select
from cacc.traffic import TRAFFIC_ID, RoadEvent

IN_PATH = InPath()  # the emulated radar's own selection: a lane's window, straight road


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
        self.choice: dict[int, Choice] = {}  # follower -> its radar's selection
        self.sees = {ev.vehicle for ev in events}  # the followers whose radar sees traffic

    def place(self, state: Array, t: float) -> None:
        """Put each car on the road once its event starts: a cut-in's ``gap`` ahead of its
        follower at that moment, a cut-out's car ``gap`` ahead of the leader at t = 0."""
        for car in self.cars:
            ev = car.event
            if car.front is not None:
                continue
            if ev.kind == "cut_in" and t >= ev.start:
                i = ev.vehicle
                car.front = float(state[i, 0]) + ev.gap + ev.length
                car.at, car.speed = t, float(state[i, 1]) + ev.rel_speed
            elif ev.kind == "cut_out":
                car.front = float(state[0, 0]) + ev.gap + ev.length
                car.at, car.speed = t, float(state[0, 1]) + ev.rel_speed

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
                                   ev.lateral(t) if ev.kind == "cut_in" else 0.0,
                                   car.speed - float(state[i, 1]), 0.0, Motion.MOVING))
        return [o for o in out if o.long_dist > 0.0]

    def target(self, i: int, state: Array, t: float) -> Choice:
        """Follower i's radar's single target this cycle (its selection carried on)."""
        choice = select(self.objects(i, state, t), self.choice.get(i, Choice()),
                        float(state[i, 1]), 0.0, IN_PATH)
        self.choice[i] = choice
        return choice

    def ahead(self, i: int, state: Array, t: float) -> tuple[float, int]:
        """The true gap to the nearest object in follower i's lane, and its ID (the
        predecessor's gap while nothing is in the lane, as a run without traffic has it)."""
        objs = self.objects(i, state, t)
        inside = [o for o in objs if abs(o.lat_dist) <= IN_PATH.half_width]
        if not inside:  # nothing ahead in the lane (or a collision): the predecessor's gap
            return float(state[i - 1, 0] - self.lengths[i - 1] - state[i, 0]), i
        o = min(inside, key=lambda o: o.long_dist)
        return o.long_dist, o.id
