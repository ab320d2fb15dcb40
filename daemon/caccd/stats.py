"""Deadline statistics of the tick loop: wake lateness, compute time, missed ticks."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# np.percentile reaches np.ma (through np.unique), which numpy 2 imports on first use: here,
# at start-up, not at the first statistics refresh mid-run (23 ms natively, ~0.6 s in the
# test VM; scipy used to import it at start-up)
import numpy.ma

WINDOW = 1000  # ticks kept for the percentiles (10 s at 100 Hz)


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


class TickStats:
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
            return Summary(0, 0, 0, 0, 0, 0, 0, 0, self.overruns, self.longest_stall)
        late, comp = self._late[:n], self._comp[:n]
        p = np.percentile(late, [50, 99, 99.9])
        c = np.percentile(comp, [50, 99])
        return Summary(float(p[0]), float(p[1]), float(p[2]), float(late.max()), float(c[0]),
                       float(c[1]), float(comp.max()), self._n, self.overruns, self.longest_stall)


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
        return [float(x) for x in np.percentile(self._v[:n], q)] if n else [0.0] * len(q)
