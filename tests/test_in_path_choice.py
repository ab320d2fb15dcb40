"""In-path target selection on the road's situations (``cacc.target_select.select``): one
row per situation, a sequence of radar cycles and the target chosen after each."""

from __future__ import annotations

import pytest

from cacc.objects import Motion, RadarObject
from cacc.target_select import Choice, InPath, path_offset, select

P = InPath()  # 1.75 m either side, 0.5 m hysteresis, 3 cycles to confirm, 5 m/s


def car(i: int, x: float, y: float = 0.0, motion: Motion = Motion.MOVING,
        v: float = 0.0) -> RadarObject:
    return RadarObject(i, x, y, v, motion=motion)


CASES = [
    # situation, own speed m/s, yaw rate rad/s, cycles of objects, target after each cycle
    ("one car ahead", 20.0, 0.0, [[car(1, 30.0)]] * 2, [1, 1]),
    ("a car in the next lane is never the target", 20.0, 0.0,
     [[car(2, 15.0, 3.5)]] * 3, [None, None, None]),
    ("the car ahead, not the nearer one beside it", 20.0, 0.0,
     [[car(1, 40.0), car(2, 12.0, -3.4)]] * 2, [1, 1]),
    ("a standing object at speed is not a target", 20.0, 0.0,
     [[car(3, 25.0, 0.2, Motion.STATIONARY)]], [None]),
    ("a standing object at walking pace is", 3.0, 0.0,
     [[car(3, 8.0, 0.2, Motion.STATIONARY)]], [3]),
    ("a queue's stopped end is a target at speed", 20.0, 0.0,
     [[car(4, 60.0, 0.0, Motion.STOPPED)]], [4]),
    ("an oncoming car never is", 20.0, 0.0,
     [[car(5, 50.0, 0.5, Motion.ONCOMING, -40.0)]], [None]),
    ("a target at the window's edge does not flicker", 20.0, 0.0,
     [[car(1, 30.0, 1.6)], [car(1, 30.0, 2.1)], [car(1, 30.0, 1.7)], [car(1, 30.0, 2.2)]],
     [1, 1, 1, 1]),
    ("leaving the wide window drops it", 20.0, 0.0,
     [[car(1, 30.0, 1.6)], [car(1, 30.0, 2.3)]], [1, None]),
    ("a cut-in takes over after three cycles inside", 20.0, 0.0,
     [[car(1, 40.0), car(2, 20.0, 3.0)], [car(1, 40.0), car(2, 20.0, 1.5)],
      [car(1, 40.0), car(2, 20.0, 0.8)], [car(1, 40.0), car(2, 20.0, 0.2)],
      [car(1, 40.0), car(2, 20.0, 0.0)]], [1, 1, 1, 2, 2]),
    ("a one-cycle ghost ahead changes nothing", 20.0, 0.0,
     [[car(1, 40.0)], [car(1, 40.0), car(9, 10.0)], [car(1, 40.0)]], [1, 1, 1]),
    ("a cut-out hands over at once to the car that was ahead", 20.0, 0.0,
     [[car(1, 20.0), car(2, 45.0)], [car(1, 20.0, 2.5), car(2, 45.0)]], [1, 2]),
    ("the window follows the curve", 20.0, 0.1,  # curvature 0.005 1/m
     [[car(1, 40.0, path_offset(40.0, 20.0, 0.1, P))]], [1]),
    ("on the straight the same car is off the path", 20.0, 0.0,
     [[car(1, 40.0, path_offset(40.0, 20.0, 0.1, P))]], [None]),
]


@pytest.mark.parametrize(("speed", "yaw", "cycles", "expected"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_the_target_chosen_cycle_by_cycle(speed: float, yaw: float,
                                          cycles: list[list[RadarObject]],
                                          expected: list[int | None]) -> None:
    last, got = Choice(), []
    for objects in cycles:
        last = select(objects, last, speed, yaw, P)
        got.append(last.target)
    assert got == expected


def test_a_change_is_flagged_once_and_the_spacing_is_from_the_bumper() -> None:
    p = InPath(behind_bumper=1.2)
    first = select([car(1, 30.0, v=-1.5)], Choice(), 20.0, 0.0, p)
    again = select([car(1, 29.9, v=-1.5)], first, 20.0, 0.0, p)
    gone = select([], again, 20.0, 0.0, p)
    assert (first.changed, again.changed, gone.changed) == (True, False, True)
    assert again.spacing == pytest.approx(28.7) and again.rel_speed == -1.5
    assert gone.target is None
