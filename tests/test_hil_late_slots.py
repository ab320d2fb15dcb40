"""The HIL's late slots lined up with the freeze probe's stops: how many a frozen machine
explains (the report shows it beside the count; the target is judged on every late slot)."""

from __future__ import annotations

import pytest

from cacc_hil.report.judge import late_in_freezes

T = 1_000_000.0  # wall seconds

# each late slot: (wall time of the wake-up, lateness in clock ms); a slot was late from
# wall - lateness to wall
LATE = [[T + 1.0, 2.0], [T + 5.0, 1.5], [T + 9.0, 30.0]]


@pytest.mark.parametrize(("gaps", "scale", "expected"), [
    (None, 1.0, None),  # no probe under SCHED_FIFO: nothing can be said
    ([], 1.0, 0),  # the probe never stopped
    ([(T + 0.9985, T + 0.9995)], 1.0, 1),  # a stop inside the first slot's lateness
    ([(T + 0.990, T + 0.997)], 1.0, 0),  # ... ended before that slot was due
    ([(T + 1.0005, T + 1.002)], 1.0, 0),  # ... began after it woke
    ([(T + 8.975, T + 8.985)], 1.0, 1),  # a 30 ms late slot spans this stop
    ([(T + 0.9985, T + 0.9995), (T + 4.9990, T + 4.9995), (T + 8.99, T + 8.995)], 1.0, 3),
    # at time scale 12 a 2 ms (clock) late slot was late for 24 ms of wall time
    ([(T + 0.980, T + 0.985)], 12.0, 1),
    ([(T + 0.980, T + 0.985)], 1.0, 0),
])
def test_late_slots_inside_a_freeze(gaps, scale, expected):
    assert late_in_freezes(LATE, gaps, scale) == expected


def test_no_late_slots_none_inside():
    assert late_in_freezes([], [(T, T + 1.0)]) == 0
