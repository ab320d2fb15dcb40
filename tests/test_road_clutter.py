"""Clutter on the emulated road (``cacc_hil.world.road``): cars in the next lane, standing
objects beside and over the road, and a radar that misses an object now and then are in
what the radar reports, and none of them is ever its target; the true gap ignores them."""

from __future__ import annotations

import numpy as np
import pytest

from cacc.objects import Motion
from cacc.scenario import load_scenario
from cacc.traffic import RoadEvent
from cacc_hil.world.road import RADAR_RANGE, Road

from .conftest import ROOT

LENGTHS = np.array([4.0, 4.0])
CLUTTER = load_scenario(str(ROOT / "config" / "scenarios" / "faults" / "clutter.yaml")).road


def platoon(t: float, speed: float = 20.0, gap: float = 30.0) -> np.ndarray:
    x1 = speed * t
    return np.array([[x1 + gap + LENGTHS[0], speed, 0.0], [x1, speed, 0.0]])


def test_the_catalogues_clutter_is_seen_and_never_the_target() -> None:
    road = Road(CLUTTER, LENGTHS)
    kinds_seen: set[Motion] = set()
    most = 0
    for k in range(1600):
        t = k * 0.01
        st = platoon(t)
        road.place(st, t)
        objs = road.objects(1, st, t)
        most = max(most, len(objs))
        kinds_seen |= {o.motion for o in objs}
        assert len({o.id for o in objs}) == len(objs)  # one ID per object
        assert all(0.0 < o.long_dist <= RADAR_RANGE for o in objs)
        assert road.target(1, st, t).target == 1
        assert road.ahead(1, st, t) == (pytest.approx(30.0), 1)
    assert kinds_seen == {Motion.MOVING, Motion.STATIONARY} and most >= 10


def test_a_drop_misses_each_object_one_cycle_in_every() -> None:
    drop = RoadEvent("drop", 1, 0.0, 2.0, 0.0, 0.0, 4.5, every=5)
    road = Road((drop,), LENGTHS)
    st = platoon(0.0)
    present = [any(o.id == 1 for o in road.seen(1, st, 0.0)) for _ in range(20)]
    assert present.count(False) == 4 and all(present[k] or present[k + 1] for k in range(19))


def test_a_missed_cycle_is_held_not_a_target_change() -> None:
    drop = RoadEvent("drop", 1, 0.0, 2.0, 0.0, 0.0, 4.5, every=2)
    road = Road((drop,), LENGTHS)
    choices = [road.target(1, platoon(k * 0.01), k * 0.01) for k in range(10)]
    assert {c.target for c in choices} == {1} and not any(c.changed for c in choices[1:])
    assert any(c.missing for c in choices)


@pytest.mark.parametrize(("lateral", "where"), [(3.5, "the next lane"), (-3.5, "the other side")])
def test_a_car_in_the_next_lane_stays_beside_us(lateral: float, where: str) -> None:
    car = RoadEvent("adjacent", 1, 0.0, 2.0, 3.0, 0.5, 4.5, lateral_at=lateral)
    road = Road((car,), LENGTHS)
    road.place(platoon(0.0), 0.0)
    o = next(o for o in road.objects(1, platoon(2.0), 2.0) if o.id != 1)
    assert (o.long_dist, o.lat_dist, o.rel_speed) == (pytest.approx(4.0), lateral, 0.5)
