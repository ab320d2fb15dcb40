"""The road around the platoon as the bench emulates it (``cacc.traffic``,
``cacc_hil.world.road``): a cut-in car enters the follower's lane and becomes its radar's
target under a new ID; a leader that leaves the lane uncovers the car ahead of it."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from cacc.errors import ConfigError
from cacc.scenario import load_scenario
from cacc.traffic import LANE_WIDTH, TRAFFIC_ID, RoadEvent
from cacc_hil.world.road import Road

from .conftest import ROOT

LENGTHS = np.array([4.0, 4.0])
CUT_IN = RoadEvent("cut_in", 1, 5.0, 2.0, 15.0, -2.0, 4.5)
CUT_OUT = RoadEvent("cut_out", 1, 5.0, 2.0, 25.0, 0.0, 4.5)


def platoon(t: float, speed: float = 20.0, gap: float = 30.0) -> np.ndarray:
    """Leader and one follower cruising: rows x, v, a."""
    x1 = speed * t
    return np.array([[x1 + gap + LENGTHS[0], speed, 0.0], [x1, speed, 0.0]])


def drive(events: tuple[RoadEvent, ...], until: float, dt: float = 0.01):
    road = Road(events, LENGTHS)
    seen = []
    for k in range(round(until / dt) + 1):
        t = k * dt
        st = platoon(t)
        road.place(st, t)
        seen.append((t, road.target(1, st, t), road.ahead(1, st, t)))
    return seen


@pytest.mark.parametrize(("ev", "t", "lateral"), [
    (CUT_IN, 4.0, LANE_WIDTH), (CUT_IN, 6.0, LANE_WIDTH / 2), (CUT_IN, 8.0, 0.0),
    (CUT_OUT, 4.0, 0.0), (CUT_OUT, 6.0, LANE_WIDTH / 2), (CUT_OUT, 8.0, LANE_WIDTH),
])
def test_a_lane_change_crosses_one_lane(ev, t, lateral):
    assert ev.lateral(t) == pytest.approx(lateral)


def test_a_cut_in_becomes_the_target_under_a_new_id_once_in_the_lane():
    seen = drive((CUT_IN,), 10.0)
    ids = [(t, c.target) for t, c, _a in seen]
    first = next(t for t, i in ids if i == TRAFFIC_ID)
    # in the window (1.75 m, halfway at t = 6 s) for three cycles, then the target
    assert 6.0 < first < 6.1
    assert {i for t, i in ids if t < 6.0} == {1}
    t, c, _ = next(s for s in seen if s[0] >= first)
    # 15 m ahead at t = 5 s, 2 m/s slower: 13 m at t = 6 s
    assert c.spacing == pytest.approx(15.0 - 2.0 * (t - 5.0), abs=1e-6)
    assert c.rel_speed == pytest.approx(-2.0)
    # the true in-lane gap follows the car from the moment it is in the lane
    assert all(a[1] == TRAFFIC_ID for t, _c, a in seen if t > 6.01)


def test_a_cut_out_uncovers_the_car_ahead():
    seen = drive((CUT_OUT,), 10.0)
    after = [c for t, c, _a in seen if t > 8.0]
    assert all(c.target == TRAFFIC_ID for c in after)
    # the leader's 30 m + its 4 m + 25 m to the car ahead
    assert after[0].spacing == pytest.approx(59.0)
    before = [c for t, c, _a in seen if t < 6.0]
    assert all(c.target == 1 and c.spacing == pytest.approx(30.0) for c in before)
    # the radar keeps the leader in its widened window a little after its centre left
    gone = next(t for t, c, _a in seen if c.target == TRAFFIC_ID)
    assert gone > next(t for t, _c, a in seen if a[1] == TRAFFIC_ID)


def test_no_traffic_is_the_predecessor_as_always():
    road = Road((), LENGTHS)
    assert road.sees == set()
    st = platoon(1.0)
    c = road.target(1, st, 1.0)
    assert (c.target, c.spacing, c.rel_speed) == (1, pytest.approx(30.0), 0.0)


@pytest.mark.parametrize(("road", "problem"), [
    ([{"kind": "cut_out", "vehicle": 2, "start": 5.0, "gap": 20.0}], "only follower 1"),
    ([{"kind": "cut_in", "vehicle": 3, "start": 5.0, "gap": 20.0}], "followers"),
    ([{"kind": "swerve", "start": 5.0, "gap": 20.0}], "kind"),
    ([{"kind": "cut_in", "start": 5.0}], "gap"),
])
def test_bad_road_events_are_one_line_each(tmp_path, road, problem):
    base = ROOT / "config" / "scenarios" / "road-base.yaml"
    p = tmp_path / "s.yaml"
    followers = [{"config": str(ROOT / "config" / f"vehicle{n}.yaml"), "speed": 20.0}
                 for n in (1, 2)]
    p.write_text(yaml.safe_dump({"base": str(base), "name": "x", "road": road,
                                 "followers": followers}))
    with pytest.raises(ConfigError) as err:
        load_scenario(str(p))
    assert problem in str(err.value) and "road[0]" in str(err.value)
