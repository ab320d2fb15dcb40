"""How far a closing gap still closes while our braking ramps up inside the envelope, and
when that leaves too little of it (``cacc.closing``)."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from cacc.closing import cannot_hold, closing_distance, latency_distance


def integrated(closing: float, accel: float, accel_min: float, jerk: float,
               dt: float = 1e-5) -> float:
    """The same distance by stepping the kinematics (the closed form's reference)."""
    x, c, a = 0.0, closing, accel
    while c > 0.0:
        a = max(a - jerk * dt, accel_min)
        c_next = c + a * dt
        x += 0.5 * (c + max(c_next, 0.0)) * dt
        c = c_next
    return x


@pytest.mark.parametrize(("closing", "accel", "accel_min", "jerk", "expected"), [
    (0.0, 0.0, -6.0, 2.5, 0.0),  # not closing
    (-3.0, 0.0, -6.0, 2.5, 0.0),  # opening
    (6.0, -6.0, -6.0, 2.5, 3.0),  # at the limit already: c^2 / (2 |a|)
    (6.0, -8.0, -6.0, 2.5, 3.0),  # harder than the limit: the limit is what holds
    # braking reaches zero closing speed inside the ramp: j t^2 / 2 = c, t = sqrt(2 c / j)
    (1.25, 0.0, -6.0, 2.5, 1.25 * 1.0 - 2.5 / 6.0),
])
def test_closing_distance_table(closing, accel, accel_min, jerk, expected):
    assert closing_distance(closing, accel, accel_min, jerk) == pytest.approx(expected)


@given(st.floats(0.0, 30.0), st.floats(-8.0, 2.5), st.floats(-8.0, -1.0), st.floats(1.0, 50.0))
def test_the_closed_form_is_the_kinematics(closing, accel, accel_min, jerk):
    want = integrated(closing, accel, accel_min, jerk, dt=1e-4)
    got = closing_distance(closing, accel, accel_min, jerk)
    assert got == pytest.approx(want, rel=2e-3, abs=2e-3)


@given(st.floats(0.1, 30.0), st.floats(0.0, 10.0), st.floats(-8.0, 2.5))
def test_faster_closing_never_needs_less_room(closing, more, accel):
    assert closing_distance(closing + more, accel, -6.0, 2.5) >= \
        closing_distance(closing, accel, -6.0, 2.5) - 1e-9


@pytest.mark.parametrize(("spacing", "closing", "held"), [
    (30.0, 5.0, True),  # 5 m/s at 30 m: the envelope brakes it off in ~4 m
    (5.0, 5.0, False),  # the same closing at 5 m: under 2 m would be left
    (8.0, 0.0, True),  # not closing at all
    (1.0, 0.0, False),  # already inside the gap to keep
])
def test_cannot_hold_leaves_min_gap(spacing, closing, held):
    out = cannot_hold(spacing, closing, 0.0, -6.0, 2.5, min_gap=2.0)
    assert (out is None) is held


@pytest.mark.parametrize(("closing", "accel", "latency", "expected"), [
    (5.0, 0.0, 0.4, (2.0, 5.0)),  # the actuator's latency at a steady speed
    (5.0, -2.0, 0.5, (2.25, 4.0)),  # already braking meanwhile
    (1.0, -5.0, 0.5, (0.1, 0.0)),  # the braking stops the closing inside the latency
])
def test_the_latency_closes_at_the_present_acceleration(closing, accel, latency, expected):
    assert latency_distance(closing, accel, latency) == pytest.approx(expected)


def test_the_latency_can_decide():
    # 5 m/s at 9.5 m: the envelope alone keeps 2.7 m, with 0.37 s of latency 0.9 m
    assert cannot_hold(9.5, 5.0, 0.0, -3.5, 2.5, 2.0) is None
    assert cannot_hold(9.5, 5.0, 0.0, -3.5, 2.5, 2.0, latency=0.367) is not None
