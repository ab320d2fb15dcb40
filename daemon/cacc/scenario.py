"""Scenario files: a leader profile, the followers with their vehicle configs, noise, the driver.

The offline simulator and the HIL bench run the same files, found by name under
``config/scenarios/`` or by path.
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .config import VehicleConfig, load_config
from .errors import ConfigError
from .faults import Expectation, Fault, parse_expect, parse_faults
from .schema import Checker, Field, between, expect_kind, non_negative, positive, read_yaml
from .traffic import RoadEvent, parse_road
from .units import ticks_of

PROFILE_KINDS = ("constant", "segments", "sine", "csv")
ENGAGE_PRESS = 0.3  # s the scripted driver holds the engage button
DRIVER_BRAKE = -3.0  # m/s^2 the scripted driver's braking, from the brake time on

SCHEMA: dict[str, Any] = {
    "base": Field("str", nullable=True, default=None),  # merged in below this file's keys
    "name": Field("str"),
    "description": Field("str", default="(no description)"),
    "duration": Field("float", check=between(0.01, 3600.0)),  # s
    "plant_step": Field("float", default=0.001, check=positive),  # s
    "leader": {
        "tau": Field("float", check=positive),  # s
        "delay": Field("float", check=non_negative),  # s
        "length": Field("float", default=4.0, check=positive),  # m
        "speed": Field("float", check=non_negative),  # m/s, initial
        "profile": {
            "kind": Field("str", default="constant", choices=PROFILE_KINDS),
            "segments": Field("list", default=[]),
            "amplitude": Field("float", default=0.0),  # m/s^2, sine of the leader's command
            "frequency": Field("float", default=0.0, check=non_negative),  # rad/s
            "start": Field("float", default=0.0, check=non_negative),  # s
            "file": Field("str", nullable=True, default=None),
        },
    },
    "followers": Field("list"),
    "faults": Field("list", default=[]),  # cacc.faults.FAULT_SCHEMA
    "road": Field("list", default=[]),  # cacc.traffic.ROAD_SCHEMA: cut-ins and cut-outs
    "expect": Field("map", nullable=True, default=None),  # cacc.faults.EXPECT_SCHEMA
    "noise": {
        "seed": Field("int", default=0),
        "spacing": Field("float", default=0.0, check=non_negative),  # m, 1 sigma
        "speed": Field("float", default=0.0, check=non_negative),  # m/s
        "accel": Field("float", default=0.0, check=non_negative),  # m/s^2
        "v2v": Field("float", default=0.0, check=non_negative),  # on v, a and u received
    },
    "driver": {
        "engage": Field("float", default=0.5, check=non_negative),  # s
        "brake": Field("float", nullable=True, default=None, check=non_negative),  # s
    },
    "hil": {  # the bench's emulation; noise and loss off by default, for comparisons
        "setpoint_timeout": Field("float", default=0.05, check=positive),  # s, DBW freshness
        "coast_time": Field("float", default=0.5, check=non_negative),  # s, then brake
        "fallback_decel": Field("float", default=-3.0, check=lambda v: None if v < 0 else
                                "must be < 0"),  # m/s^2
        "start_timeout": Field("float", default=20.0, check=positive),  # s, daemons to STANDBY
        "seed": Field("int", default=0),
        "v2v_loss": Field("float", default=0.0, check=between(0.0, 1.0)),  # probability
        "v2v_jitter": Field("float", default=0.0, check=between(0.0, 1.0)),  # s, uniform
        "noise": {  # 1 sigma, on what the sensors report
            "spacing": Field("float", default=0.0, check=non_negative),  # m
            "speed": Field("float", default=0.0, check=non_negative),  # m/s
            "accel": Field("float", default=0.0, check=non_negative),  # m/s^2
        },
        "bias": {
            "spacing": Field("float", default=0.0),
            "speed": Field("float", default=0.0),
            "accel": Field("float", default=0.0),
        },
        "quantum": {  # extra quantisation on top of the DBC's resolution, 0: none
            "spacing": Field("float", default=0.0, check=non_negative),
            "speed": Field("float", default=0.0, check=non_negative),
            "accel": Field("float", default=0.0, check=non_negative),
        },
    },
}

FOLLOWER_SCHEMA: dict[str, Any] = {
    "config": Field("str"),
    "speed": Field("float", check=non_negative),  # m/s, initial
    "spacing": Field("float", nullable=True, default=None, check=positive),  # m; None: h v + r
    # the vehicle as the HIL and the simulator emulate it, where it differs from what its
    # controller's config believes: a' = (gain u(t - delay) - a) / tau
    "plant": {
        "tau": Field("float", nullable=True, default=None, check=positive),  # s; None: config's
        "delay": Field("float", nullable=True, default=None, check=non_negative),  # s
        "gain": Field("float", default=1.0, check=positive),
    },
}

SEGMENT_SCHEMA: dict[str, Any] = {
    "duration": Field("float", check=positive),  # s
    "accel": Field("float"),  # m/s^2, the leader's command
}


@dataclass(frozen=True)
class Noise:
    seed: int
    spacing: float
    speed: float
    accel: float
    v2v: float

    @property
    def enabled(self) -> bool:
        return any(x > 0 for x in (self.spacing, self.speed, self.accel, self.v2v))


@dataclass(frozen=True)
class SensorModel:
    noise: tuple[float, float, float]  # spacing m, speed m/s, accel m/s^2
    bias: tuple[float, float, float]
    quantum: tuple[float, float, float]


@dataclass(frozen=True)
class HilSettings:
    setpoint_timeout: float  # s
    coast_time: float  # s
    fallback_decel: float  # m/s^2
    start_timeout: float  # s
    seed: int
    v2v_loss: float
    v2v_jitter: float  # s
    sensors: SensorModel


@dataclass(frozen=True)
class Actuation:
    """A follower's actuator as emulated: lag, input delay (whole ticks) and gain."""

    tau: float  # s
    delay_ticks: int
    gain: float


@dataclass(frozen=True)
class Follower:
    config: VehicleConfig
    speed: float  # m/s
    spacing: float  # m
    plant: Actuation  # what the vehicle does; ``config.ego`` is what its controller believes

    @property
    def mismatched(self) -> bool:
        p, ego = self.plant, self.config.ego
        return (p.tau, p.delay_ticks, p.gain) != (ego.tau, ego.delay_ticks, 1.0)


@dataclass(frozen=True)
class Leader:
    tau: float
    delay_ticks: int
    length: float
    speed: float
    commands: np.ndarray  # u_0 at each tick of the run, m/s^2


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    source: str
    ts: float
    plant_step: float
    steps_per_tick: int
    ticks: int
    leader: Leader
    followers: tuple[Follower, ...]
    noise: Noise
    engage_tick: int
    brake_tick: int | None
    hil: HilSettings
    faults: tuple[Fault, ...] = ()
    expect: Expectation | None = None
    road: tuple[RoadEvent, ...] = ()

    @property
    def duration(self) -> float:
        return self.ticks * self.ts

    def seen_tick(self, tick: int, every: int) -> int:
        """The tick at which a daemon first sees a driver action scripted for ``tick``: the
        first HMI frame at or after it, one every ``every`` ticks from t = 0 (the bench
        starts the scenario where every frame's cycle begins)."""
        return -(-tick // every) * every


def scenario_dir() -> Path:
    return Path(str(resources.files("cacc") / "data" / "config" / "scenarios"))


def resolve(name_or_path: str) -> Path:
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return p
    candidate = scenario_dir() / f"{name_or_path}.yaml"
    if candidate.exists():
        return candidate
    known = ", ".join(sorted(q.stem for q in scenario_dir().glob("*.yaml")))
    raise ConfigError(f"{name_or_path}: no such scenario (known: {known}; or give a file path)")


def load_scenario(name_or_path: str) -> Scenario:
    path = resolve(name_or_path)
    return parse_scenario(read_with_base(path), path)


def read_with_base(path: Path, seen: tuple[Path, ...] = ()) -> Any:
    """The file's document over its ``base:`` scenario's (maps merged, the rest replaced).

    The base's relative file names (follower configs, a CSV profile) are made absolute, so
    they keep pointing where the base meant them to.
    """
    doc = read_yaml(path)
    if not isinstance(doc, dict) or not doc.get("base"):
        return doc
    base_ref = str(doc["base"])
    base = (path.parent / base_ref) if base_ref.endswith((".yaml", ".yml")) else resolve(base_ref)
    if base.resolve() in seen or base.resolve() == path.resolve():
        raise ConfigError(f"{path}: base: {base_ref}: scenarios extend each other in a loop")
    if not base.exists():
        raise ConfigError(f"{path}: base: {base_ref}: no such scenario")
    under = read_with_base(base, (*seen, path.resolve()))
    if not isinstance(under, dict):
        raise ConfigError(f"{base}: (top level): must be a mapping")
    for f in under.get("followers") or []:
        if isinstance(f, dict) and isinstance(f.get("config"), str):
            f["config"] = str((base.parent / f["config"]).resolve())
    prof = (under.get("leader") or {}).get("profile") or {}
    if isinstance(prof, dict) and isinstance(prof.get("file"), str):
        prof["file"] = str((base.parent / prof["file"]).resolve())
    return _merge(under, {k: v for k, v in doc.items() if k != "base"})


def _merge(under: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(under)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k),
                                                                           dict) else v
    return out


def parse_scenario(doc: Any, path: Path) -> Scenario:
    src = str(path)
    expect_kind(doc, src, "scenario")
    chk = Checker(src)
    v = chk.walk(doc, SCHEMA)
    configs = _follower_configs(chk, v["followers"], path)
    if chk.problems:
        raise ConfigError(chk.problems)
    ts = configs[0][0].ts
    leader = v["leader"]
    _check_chain(chk, [cfg for cfg, _ in configs], leader["tau"], leader["delay"])
    dt = v["plant_step"]
    steps = ticks_of(ts, dt)
    if steps is None or steps < 1:
        chk.problem("plant_step", dt, f"must divide controller.ts = {ts} s into whole steps")
    leader_ticks = ticks_of(leader["delay"], ts)
    if leader_ticks is None:
        chk.problem("leader.delay", leader["delay"], f"must be a whole multiple of Ts = {ts} s")
    ticks = max(1, round(v["duration"] / ts))
    commands = _leader_commands(chk, leader["profile"], path, ts, ticks)
    engage = round(v["driver"]["engage"] / ts)
    brake = v["driver"]["brake"]
    faults = parse_faults(chk, v["faults"], len(configs),
                          lambda n: _fault_frames(configs[n - 1][0]))
    expect = parse_expect(chk, v["expect"])
    road = parse_road(chk, v["road"], len(configs))
    if chk.problems:
        raise ConfigError(chk.problems)
    followers = tuple(
        Follower(cfg, fv["speed"], fv["spacing"] if fv["spacing"] is not None
                 else cfg.gains.headway * fv["speed"] + cfg.gains.standstill,
                 _actuation(chk, cfg, fv["plant"], n))
        for n, (cfg, fv) in enumerate(configs)
    )
    if chk.problems:
        raise ConfigError(chk.problems)
    assert steps is not None and leader_ticks is not None and commands is not None
    return Scenario(
        name=v["name"], description=v["description"], source=src, ts=ts, plant_step=dt,
        steps_per_tick=steps, ticks=ticks,
        leader=Leader(leader["tau"], leader_ticks, leader["length"], leader["speed"], commands),
        followers=followers, noise=Noise(**v["noise"]), engage_tick=engage,
        brake_tick=round(brake / ts) if brake is not None else None,
        hil=_hil(v["hil"]), faults=faults, expect=expect, road=road,
    )


def _follower_configs(chk: Checker, followers_doc: list[Any] | None,
                      path: Path) -> list[tuple[VehicleConfig, dict[str, Any]]]:
    """Each follower's entry, checked, with its vehicle config loaded (relative to the
    scenario file); what is wrong is added to ``chk``."""
    if followers_doc is not None and not followers_doc:
        chk.problem("followers", followers_doc, "must list at least one follower")
    configs: list[tuple[VehicleConfig, dict[str, Any]]] = []
    for n, item in enumerate(followers_doc or []):
        fv = chk.walk(item, FOLLOWER_SCHEMA, f"followers[{n}].")
        if fv["config"] is None:
            continue
        try:
            configs.append((load_config(path.parent / fv["config"]), fv))
        except ConfigError as err:
            chk.problems.extend(err.problems)
    return configs


def _check_chain(chk: Checker, cfgs: list[VehicleConfig], prev_tau: float,
                 prev_delay: float) -> None:
    """Every follower ticks at the first one's Ts, and its ``preceding`` block describes
    the vehicle ahead of it as that vehicle really is (the leader's tau and delay first)."""
    ts = cfgs[0].ts
    for n, cfg in enumerate(cfgs):
        where = f"followers[{n}] ({cfg.source})"
        if abs(cfg.ts - ts) > 1e-12:
            chk.problem(f"{where} controller.ts", cfg.ts, f"must equal the first follower's {ts}")
        if abs(cfg.preceding.tau - prev_tau) > 1e-12:
            chk.problem(f"{where} preceding.tau", cfg.preceding.tau,
                        f"must equal the preceding vehicle's tau = {prev_tau}")
        if abs(cfg.preceding.delay_ticks * cfg.ts - prev_delay) > 1e-9:
            chk.problem(f"{where} preceding.delay", cfg.preceding.delay_ticks * cfg.ts,
                        f"must equal the preceding vehicle's delay = {prev_delay}")
        prev_tau, prev_delay = cfg.ego.tau, cfg.ego.delay_ticks * cfg.ts


def _actuation(chk: Checker, cfg: VehicleConfig, p: dict[str, Any], n: int) -> Actuation:
    """The follower's emulated actuator: its config's, but for what ``plant:`` overrides."""
    delay = cfg.ego.delay_ticks
    if p["delay"] is not None:
        ticks = ticks_of(p["delay"], cfg.ts)
        if ticks is None:
            chk.problem(f"followers[{n}].plant.delay", p["delay"],
                        f"must be a whole multiple of Ts = {cfg.ts} s")
        else:
            delay = ticks
    return Actuation(cfg.ego.tau if p["tau"] is None else p["tau"], delay, p["gain"])


def _hil(h: dict[str, Any]) -> HilSettings:
    def triple(d: dict[str, float]) -> tuple[float, float, float]:
        return d["spacing"], d["speed"], d["accel"]

    return HilSettings(
        setpoint_timeout=h["setpoint_timeout"], coast_time=h["coast_time"],
        fallback_decel=h["fallback_decel"], start_timeout=h["start_timeout"], seed=h["seed"],
        v2v_loss=h["v2v_loss"], v2v_jitter=h["v2v_jitter"],
        sensors=SensorModel(triple(h["noise"]), triple(h["bias"]), triple(h["quantum"])),
    )


def _leader_commands(chk: Checker, prof: dict[str, Any], path: Path, ts: float,
                     ticks: int) -> np.ndarray | None:
    t = np.arange(ticks) * ts
    kind = prof["kind"]
    if kind == "constant":
        return np.zeros(ticks)
    if kind == "sine":
        u = prof["amplitude"] * np.sin(prof["frequency"] * (t - prof["start"]))
        return np.where(t >= prof["start"], u, 0.0)
    if kind == "segments":
        u = np.zeros(ticks)
        start = 0.0
        if not prof["segments"]:
            chk.problem("leader.profile.segments", prof["segments"], "must list segments")
        for n, seg in enumerate(prof["segments"]):
            sv = chk.walk(seg, SEGMENT_SCHEMA, f"leader.profile.segments[{n}].")
            if sv["duration"] is None or sv["accel"] is None:
                continue
            u[(t >= start - 1e-9) & (t < start + sv["duration"] - 1e-9)] = sv["accel"]
            start += sv["duration"]
        return u
    # csv: columns t (s) and accel (m/s^2), linearly interpolated, held after the end
    if not prof["file"]:
        chk.problem("leader.profile.file", None, "is required for kind csv")
        return None
    file = path.parent / prof["file"]
    try:
        with open(file, newline="", encoding="utf-8") as fh:
            rows = [(float(r["t"]), float(r["accel"])) for r in csv.DictReader(fh)]
    except (OSError, KeyError, ValueError) as err:
        chk.problem("leader.profile.file", str(file),
                    f"must be a readable CSV with columns t, accel ({err})")
        return None
    if len(rows) < 2 or any(b[0] <= a[0] for a, b in itertools.pairwise(rows)):
        chk.problem("leader.profile.file", str(file), "needs 2+ rows with increasing t")
        return None
    tt, uu = np.array(rows).T
    if not np.all(np.isfinite(uu)) or not math.isfinite(float(tt[-1])):
        chk.problem("leader.profile.file", str(file), "holds non-finite values")
        return None
    return np.interp(t, tt, uu)


def _fault_frames(cfg: VehicleConfig) -> tuple[str, ...]:
    """What a frame fault on this follower may name: our contract's frames, and the car's
    own messages its vehicle profile maps."""
    from .profile import DEFAULT_PROFILE, Contract
    from .profile_load import load_profile

    profile = load_profile(cfg.profile or DEFAULT_PROFILE, Path(cfg.source).parent)
    ours = tuple(m.message for m in profile.inputs.values() if isinstance(m, Contract))
    return (*ours, "ACC_SETPOINT", *(name for _ch, name in profile.used))


def with_profile(sc: Scenario, profile: str | None) -> Scenario:
    """``sc`` with every follower on vehicle profile ``profile`` (a shipped name or a path;
    None: as their configs say), its channels bound by whoever runs it (the bench)."""
    if profile is None:
        return sc
    followers = tuple(dataclasses.replace(f, config=dataclasses.replace(
        f.config, profile=profile, channels={})) for f in sc.followers)
    return dataclasses.replace(sc, followers=followers)
