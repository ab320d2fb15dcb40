"""The timerfd tick clock: absolute deadlines, expiration counts for missed ticks."""

from __future__ import annotations

import time

import pytest

from caccd.ticker import TimerFd, next_boundary


def test_next_boundary():
    assert next_boundary(0.01, 12.345) == pytest.approx(12.35)
    assert next_boundary(0.01, 12.35) == pytest.approx(12.36)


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
