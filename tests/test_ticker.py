"""The timerfd tick clock: absolute deadlines, expiration counts for missed ticks."""

from __future__ import annotations

import math
import time

import pytest

from caccd.ticker import TimerFd, _timespec, next_boundary


def test_next_boundary():
    assert next_boundary(0.01, 12.345) == pytest.approx(12.35)
    assert next_boundary(0.01, 12.35) == pytest.approx(12.36)


@pytest.mark.parametrize(("seconds", "expected"), [
    (12.5, (12, 500_000_000)),
    (0.01, (0, 10_000_000)),
    (math.nextafter(68.0, 0.0), (68, 0)),  # a hair below a whole second
    (math.nextafter(68.0, 99.0), (68, 0)),
    (4.999_999_999_6, (5, 0)),  # rounds up to the next second, carried
    (4.999_999_999_4, (4, 999_999_999)),
], ids=["half", "tick", "below-whole", "above-whole", "carry", "no-carry"])
def test_timespec_nanoseconds_stay_below_one_second(seconds, expected):
    t = _timespec(seconds)
    assert (t.tv_sec, t.tv_nsec) == expected


def test_a_deadline_a_hair_below_a_whole_second_arms():
    t = TimerFd()
    try:
        whole = float(math.floor(time.monotonic()) + 2)
        t.arm(math.nextafter(whole, 0.0), 0.01)  # raised EINVAL when tv_nsec came out 10^9
        assert t.read() == 0
    finally:
        t.close()


def test_expirations_count_the_deadlines_that_passed():
    t = TimerFd()
    try:
        start = time.monotonic() + 0.005
        t.arm(start, 0.01)
        assert t.read() == 0  # nothing yet, and it does not block
        time.sleep(0.005 + 0.045)
        n = t.read()
        assert 4 <= n <= 6  # deadlines at 0, 10, 20, 30, 40 ms after start
        assert time.monotonic() >= start
    finally:
        t.close()


def test_deadlines_do_not_drift():
    t = TimerFd()
    try:
        start = time.monotonic() + 0.002
        t.arm(start, 0.001)
        time.sleep(0.3)
        total = t.read()
        expected = (time.monotonic() - start) / 0.001
        assert abs(total - expected) <= 2  # the grid stays start + k Ts
    finally:
        t.close()
