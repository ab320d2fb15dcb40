"""caccd's tick sequence on the sedan profile: three channels, the car's own frames in,
the car's own acceleration request out (its checksum the plug-in's), our V2V and status
frames on the gateway; a bad checksum or a silent channel is a fault of the inputs it
carries, by their typed codes."""

from __future__ import annotations

import dataclasses
import uuid
from collections.abc import Iterator
from dataclasses import dataclass

import can
import pytest

from cacc.config import ChannelBinding, load_config
from cacc.contract import Codec, DriverHmi, ImuAccel, RadarTarget, V2vState, WheelSpeed
from cacc.control import build_controller
from cacc.modes import Code, Mode
from cacc.profile_load import vehicle_profile
from cacc.vehicle_codec import VehicleCodec
from caccd.service import Service
from caccd.step import TickOutput

from .conftest import CONFIG

SPEED = 20.0  # m/s, both vehicles
SPACING = 30.0  # m: h v + r = 20 + 10 at 1 s headway


@dataclass
class Car:
    svc: Service
    vehicle: VehicleCodec
    codec: Codec
    senders: dict[str, can.BusABC]
    taps: dict[str, can.BusABC]
    now: float = 0.0
    k: int = 0
    silent: frozenset[str] = frozenset()
    corrupt: str | None = None  # a message whose checksum is spoiled

    def frames(self, engage: bool) -> None:
        values = {"radar": RadarTarget(True, SPACING, 0.0),
                  "speed": WheelSpeed(SPEED / self.svc.cfg.wheel_radius),
                  "accel": ImuAccel(0.0), "driver": DriverHmi(engage, False, False, 0.0)}
        counters = dict.fromkeys(("ESP_STATUS", "ACC_BUTTONS", "RADAR_TRACK"), self.k)
        for channel, fid, data in self.vehicle.encode_inputs(values, counters):
            if channel in self.silent:
                continue
            name = self.vehicle.feeds[channel][fid].codec.name
            if name == self.corrupt:
                data = data[:-1] + bytes([data[-1] ^ 0xFF])
            self.senders[channel].send(can.Message(arbitration_id=fid, data=data,
                                                   is_extended_id=False))
        if "v2v" not in self.silent:
            v2v = self.codec.encode("V2V_IN", V2vState(self.k % 256, SPEED, 0.0, 0.0), self.k)
            self.senders["v2v"].send(self.codec.message("V2V_IN", v2v))

    def tick(self, engage: bool = False) -> TickOutput:
        self.frames(engage)
        self.now += self.svc.cfg.ts
        self.k += 1
        return self.svc.advance(1, self.now)

    def sent(self, channel: str) -> list[can.Message]:
        out = []
        while (msg := self.taps[channel].recv(0)) is not None:
            out.append(msg)
        return out


@pytest.fixture
def car() -> Iterator[Car]:
    base = load_config(CONFIG / "vehicle1.yaml")
    names = {n: f"sedan-{n}-{uuid.uuid4().hex}" for n in ("vehicle", "radar", "v2v")}
    cfg = dataclasses.replace(base, profile="sedan", channels={
        n: ChannelBinding("virtual", ch) for n, ch in names.items()})
    profile, _bindings = vehicle_profile(cfg)
    buses = {n: can.Bus(interface="virtual", channel=ch) for n, ch in names.items()}
    senders = {n: can.Bus(interface="virtual", channel=ch) for n, ch in names.items()}
    taps = {n: can.Bus(interface="virtual", channel=ch) for n, ch in names.items()}
    car = Car(Service(cfg, build_controller(cfg), buses["vehicle"], clock=lambda: car.now,
                      profile=profile, buses=buses),
              VehicleCodec(profile, cfg.wheel_radius), Codec(), senders, taps)
    yield car
    for bus in (*buses.values(), *senders.values(), *taps.values()):
        bus.shutdown()


def engaged(car: Car) -> TickOutput:
    for _ in range(5):
        car.tick()
    car.tick(engage=True)  # the SET button's press: an edge
    return car.tick(engage=True)


def test_it_engages_from_the_cars_own_buttons_and_sends_the_cars_request(car: Car) -> None:
    out = engaged(car)
    assert out.mode is Mode.CACC
    requests = [m for m in car.sent("vehicle") if m.arbitration_id == 0x343]
    assert len(requests) == 7  # one per tick, on the vehicle bus
    command, bits, _counter = car.vehicle.decode_setpoint(requests[-1].data)  # checksum checked
    assert bits == {"engaged": 1.0, "takeover": 0.0}
    assert abs(command - out.command) <= 0.0005
    # our own frames are on the gateway, none on the car's buses (the taps hear the
    # sensors' frames too)
    gateway = {m.arbitration_id for m in car.sent("v2v")}
    assert {car.codec.frame_id("V2V_OUT"), car.codec.frame_id("CACC_STATUS")} <= gateway
    assert {m.arbitration_id for m in car.sent("radar")} == {0x180}  # the radar's own


def test_a_spoiled_checksum_makes_its_inputs_invalid(car: Car) -> None:
    engaged(car)
    car.corrupt = "ESP_STATUS"  # carries the IMU's acceleration and the brake pedal
    reasons = [car.tick().reason for _ in range(5)]
    changed = [r for r in reasons if r is not None]
    assert changed[0].code is Code.IMU_INVALID
    assert "IMU (ESP_STATUS) invalid (3 bad frames in a row)" in changed[0].text
    assert car.svc.inputs.imu.counts["crc"] >= 3


@pytest.mark.parametrize(("channel", "code", "mode"), [
    ("radar", Code.RADAR_TIMEOUT, Mode.SAFE_STOP),
    ("v2v", Code.V2V_TIMEOUT, Mode.ACC_FALLBACK),
])
def test_a_silent_channel_is_a_fault_of_its_own_inputs(car: Car, channel: str, code: Code,
                                                       mode: Mode) -> None:
    engaged(car)
    car.silent = frozenset({channel})
    changes = [(out.mode, out.reason) for out in (car.tick() for _ in range(15))
               if out.reason is not None]
    assert changes[0][0] is mode and changes[0][1] is not None
    assert changes[0][1].code is code
