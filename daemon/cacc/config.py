"""One vehicle's configuration: model, gains, timing, bus, limits, timeouts.

Loading validates every key; ``load_config`` raises one ConfigError carrying a line per problem.
All durations are given in seconds in the file and must be whole multiples of Ts; the loaded
object carries them as whole ticks.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from .errors import ConfigError
from .schema import (
    MISSING,
    Checker,
    Field,
    between,
    expect_kind,
    negative,
    non_negative,
    positive,
    read_yaml,
)
from .units import nearest_multiples, ticks_of

# Defaults that carry a source. ISO 15622 bounds ACC at 2 m/s^2 up, -3.5 m/s^2 (average) down;
# a CACC test vehicle is allowed firmer braking by its safety case, so the limits are configured.
ACCEL_MAX = 2.5  # m/s^2, test-vehicle envelope (ISO 15622 ACC: 2.0)
ACCEL_MIN = -6.0  # m/s^2, test-vehicle envelope (ISO 15622 ACC: -3.5 average over 2 s)
JERK_MAX = 50.0  # m/s^3, slew guard on the setpoint; above any jerk the paper's runs command
SAFE_STOP_DECEL = -3.0  # m/s^2, controlled stop when own sensors are lost
SAFE_STOP_JERK = 5.0  # m/s^3, ISO 22179 FSRA: 5 m/s^3 at low speed
TRANSITION_JERK = 2.5  # m/s^3, ISO 15622 ACC comfort bound, for CACC <-> ACC changes
OPEN_DECEL = -3.5  # m/s^2, ISO 15622 ACC's 2-s average: the most ACC brakes to open a cut-in's gap

Check = Callable[[Any], "str | None"]

def key(kind: str, default: Any = MISSING, check: Check | None = None, *,
        nullable: bool = False, choices: tuple[Any, ...] | None = None,
        ticks: bool = False) -> Any:
    """A section field and its file key, declared once: the schema, the default and, for a
    duration (``ticks``), that the file gives seconds and the object whole ticks."""
    return field(metadata={"schema": Field(kind, default, check, nullable, choices),
                           "ticks": ticks})


@dataclass(frozen=True)
class VehicleSection:
    id: int = key("int", check=non_negative)
    tau: float = key("float", check=positive)  # s, lag tau_i
    delay: int = key("float", check=non_negative, ticks=True)  # D_i
    wheel_radius: float = key("float", 0.3, between(0.1, 1.0))  # m
    length: float = key("float", 4.0, positive)  # m


@dataclass(frozen=True)
class PrecedingSection:
    tau: float = key("float", check=positive)  # s, tau_{i-1}
    delay: int = key("float", check=non_negative, ticks=True)  # D_{i-1}
    comm_delay: int = key("float", check=non_negative, ticks=True)  # D_{c,i-1}


@dataclass(frozen=True)
class ControllerSection:
    ts: float = key("float", check=between(1e-4, 10.0))  # s, sampling period
    alpha: float = key("float", check=positive)
    b: float = key("float", check=positive)
    c: float = key("float", check=non_negative)
    headway: float = key("float", check=positive)  # s, h_i
    standstill: float = key("float", check=positive)  # m, r_i


@dataclass(frozen=True)
class FallbackSection:
    headway: float = key("float", 2.0, positive)  # s, ACC headway
    alpha: float | None = key("float", None, positive, nullable=True)  # None: the CACC gains'
    b: float | None = key("float", None, positive, nullable=True)
    speed_tolerance: float = key("float", 1.5, positive)  # m/s, V2V vs radar
    return_delay: int = key("float", 2.0, non_negative, ticks=True)  # hysteresis
    # m/s at which ACC's spacing reference opens from the gap a cut-in left to its own,
    # rather than braking for the whole shortfall at once
    gap_opening: float = key("float", 1.0, positive)


@dataclass(frozen=True)
class Limits:
    accel_min: float = key("float", ACCEL_MIN, negative)  # m/s^2
    accel_max: float = key("float", ACCEL_MAX, positive)  # m/s^2
    jerk_max: float = key("float", JERK_MAX, positive)  # m/s^3
    safe_stop_decel: float = key("float", SAFE_STOP_DECEL, negative)  # m/s^2
    safe_stop_jerk: float = key("float", SAFE_STOP_JERK, positive)  # m/s^3
    transition_jerk: float = key("float", TRANSITION_JERK, positive)  # m/s^3
    spacing_max: float = key("float", 250.0, positive)  # m
    speed_max: float = key("float", 45.0, positive)  # m/s
    # m a radar spacing may differ from the previous one carried forward at its relative
    # speed under the same target ID: more is a glitch, and the frame is implausible (under
    # another ID it is another vehicle: a target change)
    spacing_jump: float = key("float", 1.0, positive)
    # m/s^2 ACC brakes at, at most, to open the gap a cut-in left; and the braking that
    # must be able to keep ``min_gap`` m to a closing target, or the driver takes over and
    # the car brakes at accel_min (cacc.closing)
    open_decel: float = key("float", OPEN_DECEL, negative)
    min_gap: float = key("float", 2.0, positive)


@dataclass(frozen=True)
class Timeouts:  # whole ticks (the file: seconds, a few periods of each input)
    radar: int = key("float", 0.05, positive, ticks=True)
    wheel_speed: int = key("float", 0.05, positive, ticks=True)
    imu: int = key("float", 0.05, positive, ticks=True)
    v2v: int = key("float", 0.1, positive, ticks=True)
    hmi: int = key("float", 0.1, positive, ticks=True)
    bad_frames: int = key("int", 3, positive)  # consecutive, make an input invalid
    # the drive-by-wire's setpoint freshness: a tick loop stalled longer has lost the
    # actuator, which is in its own fallback by then
    actuator: int = key("float", 0.05, positive, ticks=True)


@dataclass(frozen=True)
class BusSection:
    # empty: python-can's own configuration (CAN_INTERFACE, ~/.canrc, ...)
    interface: str | None = key("str", None, nullable=True)
    channel: str | None = key("str", None, nullable=True)


@dataclass(frozen=True)
class RealtimeSection:
    sched_fifo_priority: int | None = key("int", None, between(1, 99), nullable=True)
    cpu_affinity: list[int] | None = key("list", None, nullable=True)
    gc_freeze: bool = key("bool", True)
    # us; holds /dev/cpu_dma_latency so idle CPUs wake fast (0: no deep idle states)
    cpu_dma_latency: int | None = key("int", None, non_negative, nullable=True)
    # mlockall once started: no page of the daemon is evicted and read back from disk mid-tick
    lock_memory: bool = key("bool", False)


@dataclass(frozen=True)
class LoggingSection:
    level: str = key("str", "INFO", choices=("DEBUG", "INFO", "WARNING", "ERROR"))
    summary_period: float = key("float", 10.0, positive)  # s


SECTIONS: dict[str, type] = {
    "vehicle": VehicleSection, "preceding": PrecedingSection, "controller": ControllerSection,
    "fallback": FallbackSection, "limits": Limits, "timeouts": Timeouts, "bus": BusSection,
    "realtime": RealtimeSection, "logging": LoggingSection}
SCHEMA: dict[str, Any] = {
    name: {f.name: f.metadata["schema"] for f in fields(cls)} for name, cls in SECTIONS.items()}
# the vehicle profile (a shipped profile's name or a path relative to this file; none: the
# default, our contract on bus:) and each of its logical channels' python-can settings
SCHEMA["profile"] = Field("str", None, nullable=True)
SCHEMA["channels"] = Field("map", None, nullable=True)
BUS_KEYS = ("interface", "channel", "options")
DELAY_KEYS = tuple(f"{name}.{f.name}" for name, cls in SECTIONS.items() for f in fields(cls)
                   if f.metadata["ticks"])


@dataclass(frozen=True)
class ChannelBinding:
    """One logical channel's bus: python-can's interface, channel and further settings."""

    interface: str | None
    channel: str | None
    options: tuple[tuple[str, Any], ...] = ()


@dataclass(frozen=True)
class VehicleModel:
    tau: float  # s
    delay_ticks: int


@dataclass(frozen=True)
class ControlGains:
    alpha: float
    b: float
    c: float
    headway: float  # s
    standstill: float  # m


@dataclass(frozen=True)
class VehicleConfig:
    source: str
    vehicle_id: int
    ts: float  # s
    ego: VehicleModel
    preceding: VehicleModel
    comm_delay_ticks: int
    gains: ControlGains
    fallback: ControlGains
    speed_tolerance: float  # m/s
    return_delay_ticks: int
    limits: Limits
    timeouts: Timeouts
    wheel_radius: float  # m
    length: float  # m
    interface: str | None
    channel: str | None
    sched_fifo_priority: int | None
    cpu_affinity: tuple[int, ...] | None
    gc_freeze: bool
    cpu_dma_latency: int | None
    lock_memory: bool
    log_level: str
    summary_period_ticks: int
    profile: str | None = None  # None: the default profile
    channels: dict[str, ChannelBinding] = field(default_factory=dict)
    gap_opening: float = 1.0  # m/s, fallback.gap_opening

    def seconds(self, ticks: int) -> float:
        return ticks * self.ts


def _durations_in_ticks(chk: Checker, v: dict[str, Any]) -> None:
    """Every duration key (seconds in the file) as whole ticks of controller.ts, in place."""
    ts = v["controller"]["ts"]
    for dotted in DELAY_KEYS:
        section, name = dotted.split(".")
        value = v[section][name]
        if value is None or ts is None:
            continue
        n = ticks_of(value, ts)
        if n is None:
            lo, hi = nearest_multiples(value, ts)
            chk.problem(dotted, value, f"must be a whole multiple of controller.ts = {ts} s "
                                       f"(nearest valid: {lo:g} or {hi:g})")
        v[section][name] = n


def _cross_checks(chk: Checker, v: dict[str, Any]) -> None:
    lim = v["limits"]
    if lim["accel_min"] is not None and lim["safe_stop_decel"] is not None \
            and lim["safe_stop_decel"] < lim["accel_min"]:
        chk.problem("limits.safe_stop_decel", lim["safe_stop_decel"],
                    f"must not be below limits.accel_min = {lim['accel_min']}")
    aff = v["realtime"]["cpu_affinity"]
    if aff is not None and not all(isinstance(c, int) and c >= 0 for c in aff):
        chk.problem("realtime.cpu_affinity", aff, "must be a list of CPU numbers")


def parse_config(doc: Any, source: str = "<config>") -> VehicleConfig:
    expect_kind(doc, source, "vehicle config")
    chk = Checker(source)
    v = chk.walk(doc, SCHEMA)
    _durations_in_ticks(chk, v)
    _cross_checks(chk, v)
    if chk.problems:
        raise ConfigError(chk.problems)
    channels = _bindings(chk, v["channels"] or {}, v["bus"])
    if chk.problems:
        raise ConfigError(chk.problems)
    sec: dict[str, Any] = {name: cls(**v[name]) for name, cls in SECTIONS.items()}
    return dataclasses.replace(_assemble(source, **sec), profile=v["profile"],
                               channels=channels)


def _bindings(chk: Checker, doc: dict[str, Any], bus: dict[str, Any]
              ) -> dict[str, ChannelBinding]:
    """channels: each logical channel's bus; bus.interface is every channel's default."""
    out: dict[str, ChannelBinding] = {}
    for name, spec in doc.items():
        key = f"channels.{name}"
        if not isinstance(spec, dict):
            chk.problem(key, spec, "must be a mapping of interface, channel, options")
            continue
        for k in spec:
            if k not in BUS_KEYS:
                chk.problem(f"{key}.{k}", spec[k], f"unknown key (known: {', '.join(BUS_KEYS)})")
        options = spec.get("options") or {}
        if not isinstance(options, dict):
            chk.problem(f"{key}.options", options, "must map python-can bus settings")
            options = {}
        out[str(name)] = ChannelBinding(spec.get("interface", bus["interface"]),
                                        spec.get("channel"), tuple(sorted(options.items())))
    return out


def _assemble(source: str, *, vehicle: VehicleSection, preceding: PrecedingSection,
              controller: ControllerSection, fallback: FallbackSection, limits: Limits,
              timeouts: Timeouts, bus: BusSection, realtime: RealtimeSection,
              logging: LoggingSection) -> VehicleConfig:
    """The controller's view of the sections, by keyword."""
    c, f = controller, fallback
    return VehicleConfig(
        source=source, vehicle_id=vehicle.id, ts=c.ts,
        ego=VehicleModel(tau=vehicle.tau, delay_ticks=vehicle.delay),
        preceding=VehicleModel(tau=preceding.tau, delay_ticks=preceding.delay),
        comm_delay_ticks=preceding.comm_delay,
        gains=ControlGains(alpha=c.alpha, b=c.b, c=c.c, headway=c.headway,
                           standstill=c.standstill),
        fallback=ControlGains(alpha=c.alpha if f.alpha is None else f.alpha,
                              b=c.b if f.b is None else f.b, c=0.0, headway=f.headway,
                              standstill=c.standstill),
        speed_tolerance=f.speed_tolerance, return_delay_ticks=f.return_delay,
        gap_opening=f.gap_opening, limits=limits, timeouts=timeouts,
        wheel_radius=vehicle.wheel_radius, length=vehicle.length,
        interface=bus.interface, channel=bus.channel,
        sched_fifo_priority=realtime.sched_fifo_priority,
        cpu_affinity=None if realtime.cpu_affinity is None else tuple(realtime.cpu_affinity),
        gc_freeze=realtime.gc_freeze, cpu_dma_latency=realtime.cpu_dma_latency,
        lock_memory=realtime.lock_memory,
        log_level=logging.level,
        summary_period_ticks=max(1, round(logging.summary_period / c.ts)),
    )


def load_config(path: str | Path) -> VehicleConfig:
    return parse_config(read_yaml(path), str(path))
