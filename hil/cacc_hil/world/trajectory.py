"""What the world leaves: the platoon's trajectories on the daemons' tick grid."""

from __future__ import annotations

import numpy as np

from cacc.plant import Array
from cacc_hil.world.parts import TRAJECTORIES


class Trajectories:
    """Per tick and vehicle (the leader first): x, v, a as the plant had them at the tick's
    instant, and u, the command each drive-by-wire gave for that tick."""

    def __init__(self, ticks: int, ts: float, lengths: Array) -> None:
        self.ticks, self.ts, self.lengths = ticks, ts, lengths
        self.rec = {k: np.full((ticks, len(lengths)), np.nan) for k in TRAJECTORIES}
        # with traffic: the gap to, and the radar ID of, what is in each follower's lane
        self.ahead: Array | None = None
        self.ahead_id: Array | None = None

    def record_ahead(self, k: int, i: int, gap: float, target_id: int) -> None:
        if not 0 <= k < self.ticks:
            return
        if self.ahead is None or self.ahead_id is None:
            self.ahead = np.full((self.ticks, len(self.lengths)), np.nan)
            self.ahead_id = np.zeros((self.ticks, len(self.lengths)), dtype=np.int16)
        self.ahead[k, i], self.ahead_id[k, i] = gap, target_id

    def record(self, k: int, state: Array, commands: list[float], leader_u: Array) -> None:
        """Tick k's row (``state`` is the plant's at t = k Ts); the commands of tick k-1,
        which have all arrived by now."""
        if 0 <= k < self.ticks:
            self.rec["x"][k], self.rec["v"][k], self.rec["a"][k] = (
                state[:, 0], state[:, 1], state[:, 2])
        if 1 <= k <= self.ticks:
            self.rec["u"][k - 1, 1:] = commands
            self.rec["u"][k - 1, 0] = leader_u[k - 1]

    def arrays(self) -> dict[str, Array]:
        """t, and x, v, a, u as recorded, and the spacing s: to the predecessor, or, with
        traffic, to what is in the lane (and then ``ahead_id``, its radar ID)."""
        x = self.rec["x"]
        s = np.full_like(x, np.nan)
        s[:, 1:] = x[:, :-1] - x[:, 1:] - self.lengths[:-1]
        out = {"t": np.arange(self.ticks) * self.ts, **self.rec}
        if self.ahead is not None and self.ahead_id is not None:
            s = np.where(np.isnan(self.ahead), s, self.ahead)
            out["ahead_id"] = self.ahead_id
        return {**out, "s": s}
