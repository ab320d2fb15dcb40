"""A slot radar's tracks (``cacc.objects.SlotTracker``, the Delphi ESR class): a slot's
object keeps its ID while its track lives; a new-track bit, or a slot that turns valid
again, is a new object with a new ID; a slot not heard from within its timeout expires."""

from __future__ import annotations

import pytest

from cacc.objects import SlotTracker

SLOTS, TIMEOUT = 16, 0.2


def test_a_track_keeps_its_id_and_a_new_track_gets_another() -> None:
    t = SlotTracker(SLOTS, TIMEOUT)
    t.update(3, True, True, 0.0, long_dist=30.0)
    first = t.objects(0.0)[0].id
    t.update(3, True, False, 0.05, long_dist=29.5)
    assert [o.id for o in t.objects(0.05)] == [first]
    t.update(3, True, True, 0.10, long_dist=12.0)  # another car in the same slot
    (again,) = t.objects(0.10)
    assert again.id != first and again.long_dist == 12.0 and t.new_tracks == 2


def test_a_slot_that_turns_valid_again_is_a_new_object() -> None:
    t = SlotTracker(SLOTS, TIMEOUT)
    t.update(0, True, False, 0.0, long_dist=30.0)
    first = t.objects(0.0)[0].id
    t.update(0, False, False, 0.05)
    assert t.objects(0.05) == []
    t.update(0, True, False, 0.10, long_dist=30.0)  # no new-track bit: still a new object
    assert t.objects(0.10)[0].id != first


def test_slots_expire_by_timeout_and_ids_are_unique_across_slots() -> None:
    t = SlotTracker(SLOTS, TIMEOUT)
    for s in range(SLOTS):
        t.update(s, True, True, 0.0, long_dist=10.0 + s)
    assert len({o.id for o in t.objects(0.0)}) == SLOTS
    t.update(5, True, False, 0.15, long_dist=15.0)
    assert [o.long_dist for o in t.objects(0.3)] == [15.0]  # the others went silent
    t.update(7, True, False, 0.4, long_dist=17.0)  # back after its timeout: a new object
    assert t.new_tracks == SLOTS + 1


def test_a_slot_outside_the_radars_count_is_refused() -> None:
    with pytest.raises(ValueError, match=r"slot 16 outside 0\.\.15"):
        SlotTracker(SLOTS, TIMEOUT).update(16, True, True, 0.0)
