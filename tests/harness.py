"""Drive the daemon's real tick code deterministically: injected clock, no timer, no sleep."""

from __future__ import annotations

import uuid
from dataclasses import dataclass, field

import can

from cacc.config import VehicleConfig, load_config
from cacc.contract import Codec
from cacc.control import build_controller
from cacc_hil.world.script import SensorScript
from caccd.service import Service
from caccd.step import TickOutput

from .conftest import CONFIG


@dataclass
class Clock:
    t: float = 1000.0

    def __call__(self) -> float:
        return self.t


@dataclass
class Harness:
    cfg: VehicleConfig = field(default_factory=lambda: load_config(CONFIG / "vehicle1.yaml"))
    clock: Clock = field(default_factory=Clock)

    def __post_init__(self) -> None:
        self.channel = f"t-{uuid.uuid4().hex}"
        self.bus = can.Bus(interface="virtual", channel=self.channel)
        self.tap = can.Bus(interface="virtual", channel=self.channel)
        self.codec = Codec()
        self.svc = Service(self.cfg, build_controller(self.cfg), self.bus, self.codec,
                           clock=self.clock)
        self.script = SensorScript(self.cfg, self.codec)
        self.outputs: list[TickOutput] = []

    def step(self, n: int = 1, *, v2v: bool = True, hmi: bool = True, sensors: bool = True,
             missed: int = 0) -> TickOutput:
        out = None
        for _ in range(n):
            if sensors:
                for msg in self.script.cycle(v2v=v2v, hmi=hmi):
                    self.svc.on_message(msg)
            self.clock.t += self.cfg.ts * (1 + missed)
            out = self.svc.advance(1 + missed, self.clock())
            self.outputs.append(out)
        assert out is not None
        return out

    def engage(self) -> TickOutput:
        self.step(3)
        self.script.engage = True
        out = self.step()
        self.script.engage = False
        return out

    def sent(self, name: str) -> list:
        frames = []
        while (msg := self.tap.recv(0)) is not None:
            self._seen.append(msg)
        for msg in self._seen:
            if self.codec.name_of(msg.arbitration_id) == name:
                frames.append(self.codec.decode(msg.arbitration_id, msg.data))
        return frames

    @property
    def _seen(self) -> list:
        if not hasattr(self, "_seen_list"):
            self._seen_list: list = []
        return self._seen_list

    def close(self) -> None:
        self.bus.shutdown()
        self.tap.shutdown()


def code(out: TickOutput) -> object:
    """The code of why the mode changed at this tick, None if it did not."""
    return out.reason.code if out.reason is not None else None
