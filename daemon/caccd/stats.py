"""Deadline statistics of the tick loop: wake lateness, compute time, missed ticks."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

WINDOW = 1000  # ticks kept for the percentiles (10 s at 100 Hz)


def percentiles(values: np.ndarray, qs: Sequence[float]) -> list[float]:
    """``np.percentile(values, qs)`` (its default, linear method), bit for bit, from one
    ``np.partition`` of the order statistics it interpolates between.

    np.percentile's generic machinery costs ~90 us for the two 1000-tick windows here; at a
    refresh that ran inside a tick, it was the tick's compute p99 that the status frame
    reports. This is about a tenth of that. ``values`` must be finite and not empty, and
    every q in [0, 100] (np.percentile raises outside it; this does not check).
    """
    n = values.size
    last = n - 1
    at = [last * (q / 100.0) for q in qs]  # numpy's virtual index, the same float
    lo = [math.floor(x) for x in at]
    hi = [min(i + 1, last) for i in lo]  # at q = 100 both are the last, and t is 0
    part = np.partition(values, sorted({*lo, *hi}))
    out: list[float] = []
    for x, i, j in zip(at, lo, hi, strict=True):
        a, b = float(part[i]), float(part[j])
        t = x - i
        # numpy's _lerp: from the nearer end, so that t = 1 gives b exactly
        out.append(b - (b - a) * (1.0 - t) if t >= 0.5 else a + (b - a) * t)
    return out


@dataclass(frozen=True)
class Summary:
    lateness_p50: float  # s
    lateness_p99: float
    lateness_p999: float
    lateness_max: float
    compute_p50: float
    compute_p99: float
    compute_max: float
    ticks: int
    overruns: int  # ticks missed since start
    longest_stall: int  # most ticks missed at one wake-up, since start

    def as_ms(self) -> dict[str, float]:
        return {k: v * 1000.0 for k, v in self.__dict__.items() if isinstance(v, float)}


class DeadlineStats:
    """A fixed ring of the last WINDOW ticks; no allocation per tick."""

    def __init__(self, window: int = WINDOW) -> None:
        self._late = np.zeros(window)
        self._comp = np.zeros(window)
        self._n = 0
        self.overruns = 0
        self.longest_stall = 0
        self.max_lateness = 0.0  # since start
        self.max_compute = 0.0

    def record(self, lateness: float, compute: float, missed: int) -> None:
        i = self._n % self._late.size
        self._late[i] = lateness
        self._comp[i] = compute
        self._n += 1
        self.overruns += missed
        self.longest_stall = max(self.longest_stall, missed)
        self.max_lateness = max(self.max_lateness, lateness)
        self.max_compute = max(self.max_compute, compute)

    @property
    def ticks(self) -> int:
        return self._n

    def summary(self) -> Summary:
        n = min(self._n, self._late.size)
        if n == 0:
            return Summary(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, self.overruns, self.longest_stall)
        late, comp = self._late[:n], self._comp[:n]
        p = percentiles(late, (50, 99, 99.9))
        c = percentiles(comp, (50, 99))
        return Summary(p[0], p[1], p[2], float(late.max()), c[0], c[1], float(comp.max()),
                       self._n, self.overruns, self.longest_stall)


class Ring:
    """The last ``n`` values of one quantity, for percentiles in the summary line."""

    def __init__(self, n: int) -> None:
        self._v = np.zeros(n)
        self._n = 0

    def add(self, value: float) -> None:
        self._v[self._n % self._v.size] = value
        self._n += 1

    def percentiles(self, *q: float) -> list[float]:
        n = min(self._n, self._v.size)
        return percentiles(self._v[:n], q) if n else [0.0] * len(q)
