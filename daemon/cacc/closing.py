"""Whether a closing gap can still be held: the distance our braking inside the transition
envelope takes to stop closing on the vehicle ahead.

For ``latency`` s (the actuator's delay and lag: what we command now acts only then) our
acceleration stays what it is; then our deceleration grows at the envelope's jerk until its
braking limit and stays there. The vehicle ahead is taken at its present speed (a single
target gives no acceleration of its own). The gap closes by the integral of the closing
speed until that speed is zero:

* during the latency: ``c0 L + a0 L^2 / 2``;
* while braking ramps up (``t <= T1 = (a0 - a_min) / j``): ``c(t) = c0 + a0 t - j t^2 / 2``;
* then at the limit: the rest, ``c1^2 / (2 |a_min|)``.

The gap cannot be held when that distance reaches the gap less ``min_gap``; written as a
time to collision, the bound is ``s / c0 < c0 / (2 a_needed)``, so it tightens with the
closing speed rather than being one figure. Pure: no I/O, no clock.
"""

from __future__ import annotations

import math


def closing_distance(closing: float, accel: float, accel_min: float, jerk: float) -> float:
    """m the gap still closes: ``closing`` m/s (own speed minus the target's, > 0 when
    closing), own acceleration ``accel`` m/s^2 now, braking at ``jerk`` m/s^3 down to
    ``accel_min`` (< 0) m/s^2."""
    if closing <= 0.0:
        return 0.0
    a0 = accel
    if a0 <= accel_min:  # already braking at the limit (or harder): constant deceleration
        return closing * closing / (2.0 * -accel_min)
    t1 = (a0 - accel_min) / jerk
    # the closing speed reaches zero while the braking still ramps up
    t0 = (a0 + math.sqrt(a0 * a0 + 2.0 * jerk * closing)) / jerk
    t = min(t0, t1)
    x = closing * t + 0.5 * a0 * t * t - jerk * t ** 3 / 6.0
    if t0 <= t1:
        return x
    c1 = closing + a0 * t1 - 0.5 * jerk * t1 * t1
    return x + c1 * c1 / (2.0 * -accel_min)


def latency_distance(closing: float, accel: float, latency: float) -> tuple[float, float]:
    """(m closed, closing speed after) over ``latency`` s at our present ``accel``."""
    after = closing + accel * latency
    if after > 0.0 or accel >= 0.0:
        return closing * latency + 0.5 * accel * latency * latency, after
    return closing * closing / (2.0 * -accel), 0.0  # our braking stops the closing first


def cannot_hold(spacing: float, closing: float, accel: float, accel_min: float, jerk: float,
                min_gap: float, latency: float = 0.0) -> float | None:
    """The distance the gap would still close when that leaves less than ``min_gap`` m of
    ``spacing``; None while the envelope's braking can hold the gap."""
    if closing <= 0.0:
        return None if spacing >= min_gap else 0.0
    x, after = latency_distance(closing, accel, latency)
    x += closing_distance(after, accel, accel_min, jerk)
    return x if spacing - x < min_gap else None
