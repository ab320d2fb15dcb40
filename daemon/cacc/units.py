"""Conversions between seconds and whole ticks.

Every time inside the controller is a whole number of ticks; seconds appear only at the edges
(configuration files, plots).
"""

from __future__ import annotations

TICK_TOLERANCE = 1e-9  # fraction of a tick below which a duration counts as a whole multiple


def ticks_of(duration: float, period: float) -> int | None:
    """Whole number of ``period`` in ``duration``, or None when it is not a whole multiple."""
    n = duration / period
    k = round(n)
    if abs(n - k) <= TICK_TOLERANCE * max(1.0, abs(n)):
        return int(k)
    return None


def nearest_multiples(duration: float, period: float) -> tuple[float, float]:
    """The two whole multiples of ``period`` on each side of ``duration``."""
    import math

    lo = math.floor(duration / period) * period
    return round(lo, 12), round(lo + period, 12)
