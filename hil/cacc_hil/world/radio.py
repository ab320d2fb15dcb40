"""The V2V radio link: a frame reaches the follower's bus after the communication delay,
with optional loss and extra latency jitter (seeded, so runs repeat).

The HIL submits a frame at its sender's tick instant (less the HIL's publication lead), so
D_c is the delay from the sender's sample to the receiver's sample, as the controller and
the offline simulator count it (``comm_delay`` ticks), not from whenever the sender's
process got round to writing the frame.
"""

from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from cacc.contract import V2vState


@dataclass
class V2vRadio:
    delay: float  # s, D_c
    loss: float = 0.0  # probability per frame
    jitter: float = 0.0  # s, uniform extra latency
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    submitted: int = 0
    lost: int = 0
    delivered: int = 0
    _queue: list[tuple[float, int, V2vState]] = field(default_factory=list)
    _order: itertools.count = field(default_factory=itertools.count)

    def submit(self, value: V2vState, now: float, lost: bool = False,
               extra_delay: float = 0.0) -> None:
        """Send ``value``; ``lost`` and ``extra_delay`` (s) come from fault injection."""
        self.submitted += 1
        if lost or (self.loss and self.rng.random() < self.loss):
            self.lost += 1
            return
        extra = extra_delay + (self.rng.uniform(0.0, self.jitter) if self.jitter else 0.0)
        heapq.heappush(self._queue, (now + self.delay + extra, next(self._order), value))

    def next_due(self) -> float:
        return self._queue[0][0] if self._queue else math.inf

    def due(self, now: float) -> list[V2vState]:
        out = []
        while self._queue and self._queue[0][0] <= now + 1e-9:
            out.append(heapq.heappop(self._queue)[2])
        self.delivered += len(out)
        return out
