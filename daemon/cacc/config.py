"""One vehicle's configuration: model, gains, timing, bus, limits, timeouts.

Loading validates every key; ``load_config`` raises one ConfigError carrying a line per problem.
All durations are given in seconds in the file and must be whole multiples of Ts; the loaded
object carries them as whole ticks.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import ConfigError
from .schema import Checker, Field, between, negative, non_negative, positive, read_yaml
from .units import nearest_multiples, ticks_of

# Defaults that carry a source. ISO 15622 bounds ACC at 2 m/s^2 up, -3.5 m/s^2 (average) down;
# a CACC test vehicle is allowed firmer braking by its safety case, so the limits are configured.
ACCEL_MAX = 2.5  # m/s^2, test-vehicle envelope (ISO 15622 ACC: 2.0)
ACCEL_MIN = -6.0  # m/s^2, test-vehicle envelope (ISO 15622 ACC: -3.5 average over 2 s)
JERK_MAX = 50.0  # m/s^3, slew guard on the setpoint; above any jerk the paper's runs command
SAFE_STOP_DECEL = -3.0  # m/s^2, controlled stop when own sensors are lost
SAFE_STOP_JERK = 5.0  # m/s^3, ISO 22179 FSRA: 5 m/s^3 at low speed
TRANSITION_JERK = 2.5  # m/s^3, ISO 15622 ACC comfort bound, for CACC <-> ACC changes

SCHEMA: dict[str, Any] = {
    "vehicle": {
        "id": Field("int", check=non_negative),
        "tau": Field("float", check=positive),  # s, lag tau_i
        "delay": Field("float", check=non_negative),  # s, input delay D_i
        "wheel_radius": Field("float", default=0.3, check=between(0.1, 1.0)),  # m
        "length": Field("float", default=4.0, check=positive),  # m
    },
    "preceding": {
        "tau": Field("float", check=positive),  # s, tau_{i-1}
        "delay": Field("float", check=non_negative),  # s, D_{i-1}
        "comm_delay": Field("float", check=non_negative),  # s, D_{c,i-1}
    },
    "controller": {
        "ts": Field("float", check=between(1e-4, 10.0)),  # s, sampling period
        "alpha": Field("float", check=positive),
        "b": Field("float", check=positive),
        "c": Field("float", check=non_negative),
        "headway": Field("float", check=positive),  # s, h_i
        "standstill": Field("float", check=positive),  # m, r_i
    },
    "fallback": {
        "headway": Field("float", default=2.0, check=positive),  # s, ACC headway
        "alpha": Field("float", nullable=True, default=None, check=positive),
        "b": Field("float", nullable=True, default=None, check=positive),
        "speed_tolerance": Field("float", default=1.5, check=positive),  # m/s, V2V vs radar
        "return_delay": Field("float", default=2.0, check=non_negative),  # s, hysteresis
    },
    "limits": {
        "accel_min": Field("float", default=ACCEL_MIN, check=negative),
        "accel_max": Field("float", default=ACCEL_MAX, check=positive),
        "jerk_max": Field("float", default=JERK_MAX, check=positive),
        "safe_stop_decel": Field("float", default=SAFE_STOP_DECEL, check=negative),
        "safe_stop_jerk": Field("float", default=SAFE_STOP_JERK, check=positive),
        "transition_jerk": Field("float", default=TRANSITION_JERK, check=positive),
        "spacing_max": Field("float", default=250.0, check=positive),  # m
        "speed_max": Field("float", default=45.0, check=positive),  # m/s
        # m a radar spacing may differ from the previous one carried forward at its relative
        # speed: more is a glitch or a target switch, and the frame is implausible
        "spacing_jump": Field("float", default=1.0, check=positive),
    },
    "timeouts": {  # s, a few periods of each input
        "radar": Field("float", default=0.05, check=positive),
        "wheel_speed": Field("float", default=0.05, check=positive),
        "imu": Field("float", default=0.05, check=positive),
        "v2v": Field("float", default=0.1, check=positive),
        "hmi": Field("float", default=0.1, check=positive),
        # the drive-by-wire's setpoint freshness: a tick loop stalled longer has lost the
        # actuator, which is in its own fallback by then
        "actuator": Field("float", default=0.05, check=positive),
        "bad_frames": Field("int", default=3, check=positive),  # consecutive, make input invalid
    },
    "bus": {
        # empty: python-can's own configuration (CAN_INTERFACE, ~/.canrc, ...)
        "interface": Field("str", nullable=True, default=None),
        "channel": Field("str", nullable=True, default=None),
    },
    "realtime": {
        "sched_fifo_priority": Field("int", nullable=True, default=None, check=between(1, 99)),
        "cpu_affinity": Field("list", nullable=True, default=None),
        "gc_freeze": Field("bool", default=True),
        # us; holds /dev/cpu_dma_latency so idle CPUs wake fast (0: no deep idle states)
        "cpu_dma_latency": Field("int", nullable=True, default=None, check=non_negative),
    },
    "logging": {
        "level": Field("str", default="INFO", choices=("DEBUG", "INFO", "WARNING", "ERROR")),
        "summary_period": Field("float", default=10.0, check=positive),  # s
    },
}

DELAY_KEYS = ("vehicle.delay", "preceding.delay", "preceding.comm_delay",
              "fallback.return_delay", "timeouts.radar", "timeouts.wheel_speed",
              "timeouts.imu", "timeouts.v2v", "timeouts.hmi", "timeouts.actuator")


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
class Limits:
    accel_min: float  # m/s^2
    accel_max: float  # m/s^2
    jerk_max: float  # m/s^3
    safe_stop_decel: float  # m/s^2
    safe_stop_jerk: float  # m/s^3
    transition_jerk: float  # m/s^3
    spacing_max: float  # m
    speed_max: float  # m/s
    spacing_jump: float  # m


@dataclass(frozen=True)
class Timeouts:  # whole ticks
    radar: int
    wheel_speed: int
    imu: int
    v2v: int
    hmi: int
    bad_frames: int
    actuator: int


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
    log_level: str
    summary_period_ticks: int

    def seconds(self, ticks: int) -> float:
        return ticks * self.ts


def _get(doc: dict[str, Any], dotted: str) -> Any:
    section, key = dotted.split(".")
    return doc[section][key]


def parse_config(doc: Any, source: str = "<config>") -> VehicleConfig:
    chk = Checker(source)
    v = chk.walk(doc, SCHEMA)
    ts = v["controller"]["ts"]
    ticks: dict[str, int] = {}
    if ts is not None:
        for dotted in DELAY_KEYS:
            value = _get(v, dotted)
            if value is None:
                continue
            n = ticks_of(value, ts)
            if n is None:
                lo, hi = nearest_multiples(value, ts)
                chk.problem(dotted, value,
                            f"must be a whole multiple of controller.ts = {ts} s "
                            f"(nearest valid: {lo:g} or {hi:g})")
            else:
                ticks[dotted] = n
    lim = v["limits"]
    if lim["accel_min"] is not None and lim["safe_stop_decel"] is not None \
            and lim["safe_stop_decel"] < lim["accel_min"]:
        chk.problem("limits.safe_stop_decel", lim["safe_stop_decel"],
                    f"must not be below limits.accel_min = {lim['accel_min']}")
    aff = v["realtime"]["cpu_affinity"]
    if aff is not None and not all(isinstance(c, int) and c >= 0 for c in aff):
        chk.problem("realtime.cpu_affinity", aff, "must be a list of CPU numbers")
    if chk.problems:
        raise ConfigError(chk.problems)
    c, f = v["controller"], v["fallback"]
    gains = ControlGains(c["alpha"], c["b"], c["c"], c["headway"], c["standstill"])
    fallback = ControlGains(f["alpha"] if f["alpha"] is not None else c["alpha"],
                     f["b"] if f["b"] is not None else c["b"], 0.0, f["headway"], c["standstill"])
    t = v["timeouts"]
    summary_ticks = max(1, round(v["logging"]["summary_period"] / ts))
    return VehicleConfig(
        source=source,
        vehicle_id=v["vehicle"]["id"],
        ts=ts,
        ego=VehicleModel(v["vehicle"]["tau"], ticks["vehicle.delay"]),
        preceding=VehicleModel(v["preceding"]["tau"], ticks["preceding.delay"]),
        comm_delay_ticks=ticks["preceding.comm_delay"],
        gains=gains,
        fallback=fallback,
        speed_tolerance=f["speed_tolerance"],
        return_delay_ticks=ticks["fallback.return_delay"],
        limits=Limits(**lim),
        timeouts=Timeouts(ticks["timeouts.radar"], ticks["timeouts.wheel_speed"],
                          ticks["timeouts.imu"], ticks["timeouts.v2v"], ticks["timeouts.hmi"],
                          t["bad_frames"], ticks["timeouts.actuator"]),
        wheel_radius=v["vehicle"]["wheel_radius"],
        length=v["vehicle"]["length"],
        interface=v["bus"]["interface"],
        channel=v["bus"]["channel"],
        sched_fifo_priority=v["realtime"]["sched_fifo_priority"],
        cpu_affinity=tuple(aff) if aff is not None else None,
        gc_freeze=v["realtime"]["gc_freeze"],
        cpu_dma_latency=v["realtime"]["cpu_dma_latency"],
        log_level=v["logging"]["level"],
        summary_period_ticks=summary_ticks,
    )


def load_config(path: str | Path) -> VehicleConfig:
    return parse_config(read_yaml(path), str(path))
