"""The HIL's start stamp on the wall clock (through which the report lines the recordings'
wall stamps up with the tick grid) is read between two readings of its own clock, and the
tightest of several such pairs is kept: a preemption between two readings does not move it."""

from __future__ import annotations

import types

import pytest

from cacc_hil import hil_timing

OFFSET = 1000.0  # s: the wall clock minus the monotonic one, in these cases
STALL = 0.025  # s: a preemption between two readings


def _readings(pairs: list[tuple[float, float]]):  # type: ignore[no-untyped-def]
    """clock() and time.time() answering as if read in pairs (before, after), the wall
    reading taken right after ``before``."""
    clock, wall = [], []
    for before, after in pairs:
        clock += [before, after]
        wall.append(before + OFFSET)
    return iter(clock), iter(wall)


@pytest.mark.parametrize("pairs", [
    [(10.0, 10.0 + STALL), (10.026, 10.02601), (10.03, 10.03 + STALL)],  # stalled around
    [(10.0, 10.00001), (10.01, 10.01 + STALL), (10.04, 10.04 + STALL)],  # the first is tight
    [(10.0, 10.0 + STALL), (10.03, 10.03 + STALL), (10.06, 10.06001)],  # only the last
])
@pytest.mark.parametrize("time_scale", [1.0, 12.0])
def test_a_preemption_between_two_readings_does_not_move_the_start_stamp(
        monkeypatch, pairs, time_scale):
    clock, wall = _readings(pairs)
    monkeypatch.setattr(hil_timing, "time", types.SimpleNamespace(time=lambda: next(wall)))
    t_start = 10.1  # clock time of scenario t = 0
    stamp = hil_timing.wall_at(t_start, lambda: next(clock), time_scale, readings=len(pairs))
    # the tight pair's wall reading lies within 5 us of its clock readings' midpoint
    tight = min(pairs, key=lambda p: p[1] - p[0])
    expected = tight[0] + OFFSET + (t_start - tight[0]) * time_scale
    assert stamp == pytest.approx(expected, abs=1e-5 * time_scale)
