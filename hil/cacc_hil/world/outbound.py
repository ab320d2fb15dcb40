"""The world's frames out: each follower's ECUs encode through the DBC with their alive
counters, and the fault injector may change the value, the counter, the payload or the
route of a frame (drop, duplicate, delay, reorder) on its way to the channel. An input the
follower's profile maps onto the car's own messages is staged instead, and ``flush`` sends
the car's frames it made due (``cacc_hil.world.wiring``), the injector acting on them by the
car's message names."""

from __future__ import annotations

import can

from cacc.contract import Codec
from cacc.objects import RadarObject
from cacc_hil.world.injector import Injector
from cacc_hil.world.parts import FollowerEcus
from cacc_hil.world.wiring import OBJECTS, Wiring


class Outbound:
    def __init__(self, codec: Codec, injector: Injector, followers: list[FollowerEcus],
                 wires: list[Wiring]) -> None:
        self.codec, self.injector, self.followers = codec, injector, followers
        self.wires = wires
        # (follower index, its channel index, frame), in order
        self.outbox: list[tuple[int, int, can.Message]] = []

    def send(self, i: int, name: str, value: object, t: float) -> None:
        """Frame ``name`` with ``value`` from follower i's ECUs at scenario time ``t``."""
        wire = self.wires[i]
        if name == OBJECTS:
            assert isinstance(value, list)
            self._objects(i, value, t)
            return
        if wire.mapped(name):
            if self.injector.faults:
                value = self.injector.value(i, name, value, t)
            wire.stage(name, value)
            return
        k = wire.contract_on[name]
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
        for m in inj.route(i, name, msg, t, k) if inj.faults else (msg,):
            self.outbox.append((i, k, m))

    def flush(self, i: int, t: float) -> None:
        """The car's own frames that follower i's staged inputs made due, at ``t``."""
        wire = self.wires[i]
        if not wire.staged:
            return
        assert wire.vehicle is not None
        f, inj = self.followers[i], self.injector
        for k, name, signals in wire.due():
            codec = wire.vehicle.codecs[(wire.channels[k], name)]
            c = f.counters.get(name, 0)
            f.counters[name] = c + 1
            if inj.faults:
                c = inj.counter(i, name, c, t, codec.integrity.modulo)
            data = codec.encode(signals, c)
            if inj.faults:
                data = inj.payload(i, name, data, t)
            msg = can.Message(arbitration_id=codec.frame_id, data=data,
                              is_extended_id=codec.message.is_extended_frame)
            for m in inj.route(i, name, msg, t, k) if inj.faults else (msg,):
                self.outbox.append((i, k, m))

    def _objects(self, i: int, objs: list[RadarObject], t: float) -> None:
        """One cycle of follower i's object radar (``Wiring.object_frames``), numbered by
        the cycle counter; the injector acts on each frame by its message's name."""
        wire, f, inj = self.wires[i], self.followers[i], self.injector
        codec = wire.objects
        assert codec is not None
        cycle = f.counters.get(OBJECTS, 0)
        f.counters[OBJECTS] = cycle + 1
        k = wire.channels.index(codec.channel)
        names = {c.frame_id: c for c in codec.messages}
        for fid, data in wire.object_frames(objs, cycle):
            message = names[fid]
            if inj.faults:
                data = inj.payload(i, message.name, data, t)
            msg = can.Message(arbitration_id=fid, data=data,
                              is_extended_id=message.message.is_extended_frame)
            for m in inj.route(i, message.name, msg, t, k) if inj.faults else (msg,):
                self.outbox.append((i, k, m))

    def fault_traffic(self, i: int, t: float) -> None:
        """The injector's own frames for follower i's channels due by ``t`` (floods, error
        frames, delayed and reordered frames)."""
        if self.injector.faults:
            self.outbox.extend((i, k, m) for k, m in self.injector.due(i, t))
