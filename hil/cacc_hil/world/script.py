"""Scripted inputs: the frames a vehicle's sensors, HMI and V2V radio send, for the tests and
benchmarks that drive one caccd without the HIL."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import can

from cacc.config import VehicleConfig
from cacc.contract import Codec, DriverHmi, ImuAccel, RadarTarget, V2vState, WheelSpeed


@dataclass
class SensorScript:
    """Encodes one cycle of every input with running alive counters."""

    cfg: VehicleConfig
    codec: Codec = field(default_factory=Codec)
    spacing: float = 20.0
    target_id: int = 1  # the radar's ID of the vehicle ahead
    speed: float = 10.0
    accel: float = 0.0
    pred_speed: float = 10.0
    pred_accel: float = 0.0
    pred_input: float = 0.0
    engage: bool = False
    disengage: bool = False
    brake: bool = False
    gas: float = 0.0
    seq: int = 0
    counters: dict[str, int] = field(default_factory=dict)

    def _frame(self, name: str, value: object) -> can.Message:
        n = self.counters.get(name, 0)
        self.counters[name] = n + 1
        return self.codec.message(name, self.codec.encode(name, value, n))

    def cycle(self, v2v: bool = True, hmi: bool = True) -> list[can.Message]:
        out = [
            self._frame("RADAR_TARGET", RadarTarget(True, self.spacing,
                                                    self.pred_speed - self.speed,
                                                    self.target_id)),
            self._frame("WHEEL_SPEED", WheelSpeed(self.speed / self.cfg.wheel_radius)),
            self._frame("IMU_ACCEL", ImuAccel(self.accel)),
        ]
        if v2v:
            seq = self.seq % self.codec.modulo("V2V_IN", "SeqNr")
            out.append(self._frame("V2V_IN", V2vState(seq, self.pred_speed,
                                                      self.pred_accel, self.pred_input)))
        self.seq += 1
        if hmi:
            out.append(self._frame("DRIVER_HMI", DriverHmi(self.engage, self.disengage,
                                                           self.brake, self.gas)))
        return out


def feed(bus: can.BusABC, script: SensorScript, seconds: float, engage_after: float) -> None:
    """Send ``script``'s cycles on ``bus`` every tick for ``seconds`` of real time, the
    driver's engage press held from ``engage_after`` seconds on."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        script.engage = time.monotonic() - t0 > engage_after
        for m in script.cycle():
            bus.send(m)
        time.sleep(script.cfg.ts)
