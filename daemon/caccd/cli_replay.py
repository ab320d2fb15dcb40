"""``cacc replay LOG [LOG ...] --config FILE``: recompute a recorded run's setpoints offline.

The daemon's own subcommand of ``cacc`` (entry point ``cacc.commands``): it runs the
daemon's tick over the log.

LOG is one vehicle's channel as candump -L or the bench recorded it (``.log``, or ``.log.gz``).
Exit status 0 when every recomputed setpoint equals the recorded one, 1 when they differ.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from cacc.errors import ConfigError
from cacc.modes import Mode


def add_subparser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("replay", help="feed a recorded log through the controller offline")
    p.add_argument("log", nargs="+",
                   help="candump -L / bench log of one vehicle's channel; on a vehicle "
                        "profile with several channels, one per channel in the profile's "
                        "order (the bench's vcanN.log, vcanN-LOGICAL.log)")
    p.add_argument("--config", required=True, help="vehicle configuration (YAML)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=_do_replay)


def _fmt(sp: Any) -> str:
    return (f"mode {Mode(sp.mode).name}, engaged {int(sp.engaged)}, "
            f"takeover {int(sp.takeover_request)}, accel {sp.accel_cmd:+.3f} m/s^2")


def _read(path: Path) -> list[Any]:
    import can

    if not path.exists():
        raise ConfigError(f"{path}: no such log file")
    try:
        with can.LogReader(str(path)) as reader:
            return list(reader)
    except (OSError, ValueError) as err:
        raise ConfigError(f"{path}: not a readable CAN log ({err})") from err


def _do_replay(args: argparse.Namespace) -> int:
    from cacc.config import load_config
    from cacc.profile import DEFAULT_PROFILE
    from cacc.profile_load import load_profile

    from .replay import replay
    from .replay_profile import replay_channels

    cfg = load_config(args.config)
    profile = load_profile(cfg.profile or DEFAULT_PROFILE, Path(cfg.source).parent)
    channels = list(profile.channels)
    if len(args.log) != len(channels):
        raise ConfigError(f"{cfg.source}: profile {profile.name} has {len(channels)} "
                          f"channel(s) ({', '.join(channels)}): give one log each, in that "
                          f"order (got {len(args.log)})")
    recorded = {ch: _read(Path(log)) for ch, log in zip(channels, args.log, strict=True)}
    path = Path(args.log[0])
    if profile.used or len(channels) > 1:  # the car's own frames, or several channels
        res = replay_channels(recorded, cfg, profile)
    else:
        res = replay(recorded[channels[0]], cfg)
    if args.json:
        doc = {"log": str(path), "config": cfg.source, "ticks": res.ticks,
               "identical": res.identical, "differing": res.differing,
               "max_accel_error": res.max_accel_error, "warnings": res.warnings,
               "first_divergence": None if res.first is None else {
                   "tick": res.first.tick, "t": round(res.first.time, 3),
                   "recorded": _fmt(res.first.recorded), "replayed": _fmt(res.first.replayed)}}
        print(json.dumps(doc, indent=2))
        return 0 if res.identical else 1
    for w in res.warnings:
        print(f"warning: {w}")
    if res.ticks == 0:
        return 1
    if res.identical:
        print(f"{path}: {res.ticks} ticks replayed with {cfg.source}: identical")
        return 0
    print(f"{path}: {res.ticks} ticks replayed with {cfg.source}: "
          f"{res.differing} setpoints differ, max |d accel| {res.max_accel_error:.3f} m/s^2")
    if res.first is not None:
        f = res.first
        print(f"first divergence at tick {f.tick} (t = {f.time:.2f} s after the first tick)")
        print(f"  recorded: {_fmt(f.recorded)}")
        print(f"  replayed: {_fmt(f.replayed)}")
    return 1
