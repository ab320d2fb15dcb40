"""Properties of the in-path selection over random object lists (``cacc.target_select``):
the target is always one of the cycle's objects, inside the window (the narrow one when it
is new), never oncoming nor, above the speed for it, stationary; and it changes away from
a target that is still there and inside the wide window only for a nearer object that was
in the narrow window for ``confirm`` cycles in a row."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from cacc.objects import Motion, RadarObject
from cacc.target_select import Choice, InPath, may_be_target, off_path, select

P = InPath(half_width=1.75, hysteresis=0.5, confirm=3, stationary_above=5.0)
COASTING = InPath(half_width=1.75, hysteresis=0.5, confirm=3, stationary_above=5.0, coast=2)

objects = st.builds(
    RadarObject, id=st.integers(0, 5), long_dist=st.floats(-5.0, 120.0),
    lat_dist=st.floats(-6.0, 6.0), rel_speed=st.floats(-20.0, 20.0),
    motion=st.sampled_from(list(Motion)))
cycle = st.lists(objects, max_size=6, unique_by=lambda o: o.id)
drives = st.lists(st.tuples(cycle, st.floats(0.0, 40.0), st.floats(-0.3, 0.3)),
                  min_size=1, max_size=40)


def run(drive: list[tuple[list[RadarObject], float, float]], p: InPath = P) -> list[Choice]:
    last, out = Choice(), []
    for objs, speed, yaw in drive:
        last = select(objs, last, speed, yaw, p)
        out.append(last)
    return out


@settings(max_examples=400, deadline=None)
@given(drives)
def test_the_target_is_an_object_inside_the_window_that_may_be_one(drive):
    for (objs, speed, yaw), choice, before in zip(drive, run(drive), [Choice(), *run(drive)],
                                                  strict=False):
        if choice.target is None:
            assert not any(may_be_target(o, speed, P)
                           and off_path(o, speed, yaw, P) <= P.half_width for o in objs)
            continue
        o = next(o for o in objs if o.id == choice.target)
        assert may_be_target(o, speed, P) and o.motion is not Motion.ONCOMING
        width = P.half_width if choice.target != before.target else P.half_width + P.hysteresis
        assert off_path(o, speed, yaw, P) <= width
        assert choice.spacing == o.long_dist - P.behind_bumper
        assert choice.changed == (choice.target != before.target)


def nearer_inside(objs: list[RadarObject], than: RadarObject, speed: float,
                  yaw: float) -> int | None:
    """The nearest object in the narrow window, if it is nearer than ``than``."""
    inside = [o for o in objs if may_be_target(o, speed, P)
              and off_path(o, speed, yaw, P) <= P.half_width]
    nearest = min(inside, key=lambda o: o.long_dist, default=None)
    return nearest.id if nearest is not None and nearest.long_dist < than.long_dist else None


@settings(max_examples=400, deadline=None)
@given(drives)
def test_a_target_still_there_gives_way_only_to_a_confirmed_nearer_object(drive):
    choices = run(drive)
    for k in range(1, len(drive)):
        a, b = choices[k - 1].target, choices[k].target
        if a is None or a == b:
            continue
        objs, speed, yaw = drive[k]
        old = next((o for o in objs if o.id == a), None)
        if old is None or not may_be_target(old, speed, P) \
                or off_path(old, speed, yaw, P) > P.half_width + P.hysteresis:
            continue  # the old target is gone: any object in the window may follow
        # the old one is still a fine target: the new one was nearer and inside for
        # ``confirm`` cycles running, each measured against the target of its own cycle
        assert b is not None and k >= P.confirm  # the old one was chosen first
        for j in range(k - P.confirm + 1, k + 1):
            objs_j, speed_j, yaw_j = drive[j]
            held = next(o for o in objs_j if o.id == choices[j - 1].target)
            assert nearer_inside(objs_j, held, speed_j, yaw_j) == b


@settings(max_examples=400, deadline=None)
@given(drives)
def test_a_missing_target_is_held_for_its_coast_cycles_at_most(drive):
    """A radar that misses its target for a cycle: the choice holds it, at its last spacing,
    ``coast`` cycles at most, and never while a nearer object is in the narrow window; a
    choice that holds nothing is the one without coasting."""
    choices = run(drive, COASTING)
    for k, (choice, (objs, speed, yaw)) in enumerate(zip(choices, drive, strict=True)):
        if choice.missing == 0:
            if choice.target is not None:
                assert any(o.id == choice.target for o in objs)
            continue
        before = choices[k - 1]
        assert k >= 1 and choice.target == before.target and not choice.changed
        assert choice.missing == before.missing + 1 <= COASTING.coast
        assert (choice.spacing, choice.rel_speed) == (before.spacing, before.rel_speed)
        assert all(o.id != choice.target for o in objs)
        assert nearer_inside(objs, RadarObject(-1, choice.spacing, 0.0, 0.0), speed, yaw) \
            is None
