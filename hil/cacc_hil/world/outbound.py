"""The world's frames out: each follower's ECUs encode through the DBC with their alive
counters, and the fault injector may change the value, the counter, the payload or the
route of a frame (drop, duplicate, delay, reorder) on its way to the channel."""

from __future__ import annotations

import can

from cacc.contract import Codec
from cacc_hil.world.injector import Injector
from cacc_hil.world.parts import FollowerEcus


class Outbound:
    def __init__(self, codec: Codec, injector: Injector, followers: list[FollowerEcus]) -> None:
        self.codec, self.injector, self.followers = codec, injector, followers
        self.outbox: list[tuple[int, can.Message]] = []  # (follower index, frame), in order

    def send(self, i: int, name: str, value: object, t: float) -> None:
        """Frame ``name`` with ``value`` from follower i's ECUs at scenario time ``t``."""
        f = self.followers[i]
        c = f.counters.get(name, 0)
        f.counters[name] = c + 1
        inj = self.injector
        if inj.faults:
            value = inj.value(i, name, value, t)
            c = inj.counter(i, name, c, t)
        data = self.codec.encode(name, value, c)
        if inj.faults:
            data = inj.payload(i, name, data, t)
        msg = self.codec.message(name, data)
        for m in inj.route(i, name, msg, t) if inj.faults else (msg,):
            self.outbox.append((i, m))

    def fault_traffic(self, i: int, t: float) -> None:
        """The injector's own frames for follower i's channel due by ``t`` (floods, error
        frames, delayed and reordered frames)."""
        if self.injector.faults:
            self.outbox.extend((i, m) for m in self.injector.due(i, t))
