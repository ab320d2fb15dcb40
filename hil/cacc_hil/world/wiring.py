"""A follower's buses as its vehicle profile lays them out, for the emulated world.

The world thinks in our contract's frames (a radar target, a wheel speed, the driver's
HMI). ``Wiring`` says on which of the follower's logical channels each goes and, for an input
the profile maps onto the car's own messages, encodes the car's frames instead: a message
goes out whenever one of the contract frames it stands for is due (the ESP frame with the
IMU's 10 ms, the buttons with the HMI's 20 ms), carrying the newest value of every input it
has a part of. The other way, it reads the car's acceleration request for the
drive-by-wire. Pure, as the world is.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cacc.config import VehicleConfig
from cacc.contract import Codec
from cacc.errors import FrameError
from cacc.objects import RadarObject
from cacc.profile import (
    CONTRACT_INPUTS,
    DEFAULT_PROFILE,
    STATUS_MESSAGES,
    Contract,
    DriverMap,
    Profile,
)
from cacc.profile_load import load_profile
from cacc.radar_slots import ObjectCodec, SlotAssigner, SlotCodec
from cacc.vehicle_codec import VehicleCodec
from cacc_hil.world.dbw import SetpointReader, contract_setpoints

# the contract's frame for each of the profile's inputs, and back
FRAME_OF = CONTRACT_INPUTS
INPUT_OF = {frame: name for name, frame in CONTRACT_INPUTS.items()}
SETPOINT = "ACC_SETPOINT"  # the fault injector's and the drive-by-wire's name for it
OBJECTS = "RADAR_OBJECTS"  # the world's name for an object radar's cycle
OBJECT_CYCLE_MS = 50  # ms, an object radar's cycle when its DBC gives none (ARS408: ~72)



def follower_profile(cfg: VehicleConfig) -> Profile:
    return load_profile(cfg.profile or DEFAULT_PROFILE, Path(cfg.source).parent)


@dataclass
class Wiring:
    profile: Profile
    vehicle: VehicleCodec | None
    channels: list[str]  # the profile's logical channels, in order: index k on the shell
    contract_on: dict[str, int]  # contract frame -> channel index
    staged: set[str] = field(default_factory=set)  # mapped inputs due in this slot
    latest: dict[str, Any] = field(default_factory=dict)  # mapped input -> newest value
    slots: SlotAssigner | None = None  # a slot radar's objects in their slots

    @classmethod
    def of(cls, cfg: VehicleConfig) -> Wiring:
        profile = follower_profile(cfg)
        vehicle = VehicleCodec(profile, cfg.wheel_radius) if profile.used else None
        channels = list(profile.channels)
        on = {m.message: channels.index(m.channel) for m in profile.inputs.values()
              if isinstance(m, Contract)}
        on["V2V_OUT"] = channels.index(profile.v2v_out.channel)
        on.update(dict.fromkeys(STATUS_MESSAGES, channels.index(profile.status_channel)))
        if isinstance(profile.setpoint, Contract):
            on[SETPOINT] = channels.index(profile.setpoint.channel)
        return cls(profile, vehicle, channels, on)

    @property
    def objects(self) -> ObjectCodec | None:
        """The object radar's codec, either layout, when the profile's radar is one."""
        return self.vehicle.objects if self.vehicle is not None else None

    def objects_every(self, slot: float) -> int:
        """Slots between two of the object radar's cycles: its first message's cycle time
        in its DBC (OBJECT_CYCLE_MS without one)."""
        if self.objects is None:
            return 1
        ms = self.objects.messages[0].message.cycle_time or OBJECT_CYCLE_MS
        return max(1, round(ms / 1000 / slot))

    def object_frames(self, objs: list[RadarObject], cycle: int) -> list[tuple[int, bytes]]:
        """One cycle of the object radar, (frame ID, payload): a list radar's header and
        object frames, or a slot radar's every slot, its objects kept in their slots."""
        codec, seen = self.objects, self.sensor_view(objs)
        assert codec is not None
        if isinstance(codec, SlotCodec):
            if self.slots is None:
                self.slots = SlotAssigner(len(codec.messages))
            return codec.encode(self.slots.assign(seen), cycle)
        return codec.encode(seen, cycle)

    def sensor_view(self, objs: list[RadarObject]) -> list[RadarObject]:
        """Objects as the radar measures them: from the sensor, not our bumper and axis."""
        assert self.objects is not None
        p = self.objects.map.in_path
        return [dataclasses.replace(o, long_dist=o.long_dist + p.behind_bumper,
                                    lat_dist=o.lat_dist - p.left_of_axis) for o in objs]

    def mapped(self, frame: str) -> bool:
        """Whether contract frame ``frame`` stands for an input the car's own frames carry."""
        return frame not in self.contract_on and frame in INPUT_OF

    def stage(self, frame: str, value: Any) -> None:
        name = INPUT_OF[frame]
        self.staged.add(name)
        self.latest[name] = value

    def due(self) -> list[tuple[int, str, dict[str, float]]]:
        """The car's frames the staged inputs make due, (channel index, message, signals),
        each with the newest value of every input it has a part of; clears the stage."""
        assert self.vehicle is not None
        due = {m for name in self.staged for m in self.vehicle.inputs[name].messages}
        self.staged.clear()
        return [(self.channels.index(ch), msg, signals)
                for (ch, msg), signals in self.vehicle.signals_for(self.latest, due).items()]

    # -- the other way: what the daemon sent -------------------------------------------------

    def setpoint_frame(self, codec: Codec) -> tuple[int, int]:
        """(channel index, frame ID) of the setpoint the daemon sends."""
        if self.vehicle is None or self.vehicle.setpoint is None:
            return self.contract_on[SETPOINT], codec.frame_id(SETPOINT)
        accel = self.vehicle.setpoint.accel
        return self.channels.index(accel.channel), accel.message.frame_id

    def received(self, k: int, codec: Codec) -> list[tuple[int, bool]]:
        """(frame ID, extended) of what the world reads on channel ``k``: the setpoint, our
        V2V_OUT and status frames, where the profile puts them (the shell's filters)."""
        out = [(fid, False) for name, on in self.contract_on.items()
               if on == k and name in (SETPOINT, "V2V_OUT", *STATUS_MESSAGES)
               for fid in (codec.frame_id(name),)]
        sk, sid = self.setpoint_frame(codec)
        if sk == k and (sid, False) not in out:
            assert self.vehicle is not None and self.vehicle.setpoint is not None
            out.append((sid, self.vehicle.setpoint_extended))
        return out

    def setpoint_reader(self, codec: Codec) -> tuple[SetpointReader, int]:
        """How the drive-by-wire reads a setpoint payload: (counter, engaged, m/s^2), and
        the counter's cycle."""
        vehicle = self.vehicle
        if vehicle is None or vehicle.setpoint is None:
            return contract_setpoints(codec)
        message = vehicle.setpoint.accel.message.name
        codec_of = vehicle.codecs[(vehicle.setpoint.accel.channel, message)]

        def own(frame_id: int, data: bytes) -> tuple[int | None, bool, float]:
            if frame_id != codec_of.frame_id:
                raise FrameError(f"frame 0x{frame_id:X} is not {message}", "unknown")
            command, bits, counter = vehicle.decode_setpoint(data)
            return counter, bits.get("engaged", 1.0) >= 0.5, command

        return own, codec_of.integrity.modulo

    # -- the report's questions --------------------------------------------------------------

    def engage_frame(self, codec: Codec) -> tuple[int, int]:
        """(channel index, frame ID) of the frame that carries the driver's engage."""
        driver = self.profile.inputs["driver"]
        if isinstance(driver, Contract):
            return self.channels.index(driver.channel), codec.frame_id(driver.message)
        assert isinstance(driver, DriverMap)
        ref = driver.engage
        return self.channels.index(ref.channel), ref.message.frame_id

    def name_of(self, k: int, frame_id: int, codec: Codec) -> str | None:
        """The name of frame ``frame_id`` on channel ``k``: a mapped vehicle message's, else
        our contract's; None for neither."""
        channel = self.channels[k]
        for (ch, name), used in self.profile.used.items():
            if ch == channel and used.message.frame_id == frame_id:
                return name
        return codec.name_of(frame_id)
