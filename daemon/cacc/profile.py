"""Vehicle profiles: a vehicle's own DBCs mapped onto the controller's inputs and outputs.

A profile (YAML) names logical channels (``vehicle``, ``radar``, ``v2v``: names of its
choosing), the DBC files each channel speaks, each mapped message's integrity scheme and
timeout, and where every input and output lives. The vehicle config binds each logical
channel to an interface, so one profile serves every car of a model. ``parse_profile``
checks the whole profile against its DBCs and raises one ConfigError with a line per
problem; ``cacc check-config`` and ``caccd`` print the same lines.

An input or output may be our own contract's frame (``contract: V2V_IN``): the frames of
``dbc/cacc.dbc`` with their E2E profile 1 header, decoded by ``cacc.contract.Codec``. The
default profile is the contract on one channel, byte for byte what the daemon always sent.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from cantools.database.can import Database, Message, Signal

from .integrity import Integrity
from .objects import Motion
from .target_select import InPath

DEFAULT_PROFILE = "default"
CONTRACT_DBC = "cacc.dbc"
DEFAULT_TIMEOUT_CYCLES = 5  # cycles of a message's GenMsgCycleTime before it has timed out
CONTRACT_INPUTS = {"radar": "RADAR_TARGET", "speed": "WHEEL_SPEED", "accel": "IMU_ACCEL",
                   "driver": "DRIVER_HMI", "v2v": "V2V_IN"}
CONTRACT_OUTPUTS = {"setpoint": "ACC_SETPOINT", "v2v": "V2V_OUT"}
STATUS_MESSAGES = ("CACC_STATUS", "CACC_TICK_STATS", "CACC_MODE_CHANGE")
# what a setpoint frame's other signals may carry, besides a constant
SETPOINT_WORDS = ("engaged", "takeover", "braking", "mode")
TOP_KEYS = ("name", "description", "channels", "messages", "inputs", "outputs",
            "timeout_cycles")


def shipped_dir(kind: str) -> Path:
    """The installed profiles (``profiles``) or DBC files (``dbc``)."""
    base = Path(str(resources.files("cacc") / "data"))
    return base / "config" / "profiles" if kind == "profiles" else base / "dbc"


@dataclass(frozen=True)
class ChannelSpec:
    name: str
    files: tuple[Path, ...]
    dbs: tuple[Database, ...]
    strict: bool


@dataclass(frozen=True)
class SignalRef:
    """One mapped signal: where it is, in which unit, and, for a flag, which values are on."""

    key: str  # where in the profile, for problem lines
    channel: str
    message: Message
    signal: Signal
    unit: str | None
    equals: frozenset[int] | None = None
    above: float | None = None

    @property
    def flag(self) -> bool:
        return self.equals is not None or self.above is not None

    @property
    def name(self) -> str:
        return f"{self.message.name}.{self.signal.name}"


@dataclass(frozen=True)
class Contract:
    channel: str
    message: str  # a message of dbc/cacc.dbc


@dataclass(frozen=True)
class RadarMap:
    spacing: SignalRef
    rel_speed: SignalRef  # the target's speed relative to ours, or (absolute) its own
    valid: SignalRef | None  # None: a target whenever the frame arrives
    absolute: bool = False  # rel_speed is the target's own speed (target_speed:)
    target_id: SignalRef | None = None  # the radar's ID of its target (None: not given)


@dataclass(frozen=True)
class ObjectsMap:
    """An object radar in the list layout (the ARS408 class): each measurement cycle a
    header with the object count and a cycle counter, then one frame per object. The
    daemon assembles each cycle (``cacc.objects``) and picks the in-path target
    (``cacc.target_select``), which it reads as a single target."""

    count: SignalRef  # the header's object count
    cycle: SignalRef  # the header's cycle counter
    id: SignalRef  # per object: the radar's object ID
    long_dist: SignalRef  # m ahead of the sensor
    lat_dist: SignalRef  # m left of the sensor's axis
    rel_speed: SignalRef  # the object's longitudinal speed less ours
    lat_speed: SignalRef | None
    motion: SignalRef | None  # the dynamic property, read through ``motions``
    motions: tuple[tuple[int, Motion], ...]  # the motion signal's raw values
    in_path: InPath  # the lane window, its hysteresis, the sensor's mounting


@dataclass(frozen=True)
class SlotRefs:
    """One track slot's message: its signals, each the slot message's own."""

    valid: SignalRef
    new_track: SignalRef
    long_dist: SignalRef
    lat_dist: SignalRef
    rel_speed: SignalRef
    lat_speed: SignalRef | None
    motion: SignalRef | None


@dataclass(frozen=True)
class SlotsMap:
    """An object radar in the fixed track slot layout (the Delphi ESR class): one message
    per slot, all sent each cycle in slot order, each with a valid and a new-track bit. The
    daemon keeps the slots' tracks (``cacc.objects.SlotTracker``) and, as the last slot's
    frame closes a cycle, picks the in-path target."""

    slots: tuple[SlotRefs, ...]  # by slot index
    motions: tuple[tuple[int, Motion], ...]  # the motion signal's raw values
    in_path: InPath


@dataclass(frozen=True)
class SpeedMap:
    signals: tuple[SignalRef, ...]  # their mean is the speed


@dataclass(frozen=True)
class AccelMap:
    signal: SignalRef
    sign: float  # +1: the DBC's positive is forward; -1: backward
    yaw_rate: SignalRef | None = None  # positive to the left; the in-path window's curve


@dataclass(frozen=True)
class DriverMap:
    engage: SignalRef
    cancel: SignalRef
    brake: SignalRef
    gas: SignalRef | None  # a level in %, or a flag (100 % while on)


@dataclass(frozen=True)
class SetpointMap:
    accel: SignalRef
    bits: tuple[tuple[Signal, str | float], ...]  # signal, a SETPOINT_WORDS word or a constant


InputMap = Contract | RadarMap | ObjectsMap | SlotsMap | SpeedMap | AccelMap | DriverMap


@dataclass(frozen=True)
class Used:
    """A vehicle message the profile maps, with its integrity and (received) timeout."""

    channel: str
    message: Message
    integrity: Integrity
    timeout: float | None  # s; None for a message the controller sends


@dataclass(frozen=True)
class Profile:
    name: str
    source: str
    channels: dict[str, ChannelSpec]
    inputs: dict[str, InputMap]
    setpoint: Contract | SetpointMap
    status_channel: str
    v2v_out: Contract
    used: dict[tuple[str, str], Used]  # (channel, message name)

    def refs(self) -> list[SignalRef]:
        """Every mapped signal, inputs then the setpoint."""
        out: list[SignalRef] = []
        for m in self.inputs.values():
            out.extend(_refs_of(m))
        if isinstance(self.setpoint, SetpointMap):
            out.append(self.setpoint.accel)
        return out


def _refs_of(m: object) -> list[SignalRef]:
    if isinstance(m, RadarMap):
        return [r for r in (m.spacing, m.rel_speed, m.valid, m.target_id) if r is not None]
    if isinstance(m, ObjectsMap):
        return [r for r in (m.count, m.cycle, m.id, m.long_dist, m.lat_dist, m.rel_speed,
                            m.lat_speed, m.motion) if r is not None]
    if isinstance(m, SlotsMap):
        return [r for s in m.slots for r in (s.valid, s.new_track, s.long_dist, s.lat_dist,
                                              s.rel_speed, s.lat_speed, s.motion)
                if r is not None]
    if isinstance(m, SpeedMap):
        return list(m.signals)
    if isinstance(m, AccelMap):
        return [r for r in (m.signal, m.yaw_rate) if r is not None]
    if isinstance(m, DriverMap):
        return [r for r in (m.engage, m.cancel, m.brake, m.gas) if r is not None]
    return []


class Problems:
    def __init__(self, source: str) -> None:
        self.source = source
        self.lines: list[str] = []

    def add(self, key: str, value: Any, rule: str) -> None:
        shown = "(missing)" if value is None else repr(value)
        self.lines.append(f"{self.source}: {key}: {shown}: {rule}")
