"""``cacc check-config FILE...``: validate vehicle configs, vehicle profiles or scenarios, one
line per problem. A vehicle config is checked with its profile (the default without a
``profile:`` line) and its channel bindings; a profile alone against its DBCs."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..config import load_config
from ..errors import ConfigError
from ..profile_load import parse_profile, vehicle_profile
from ..scenario import load_scenario
from ..schema import read_yaml

PROFILE_KEYS = frozenset({"inputs", "outputs", "channels"})  # what only a profile has


def add_subparser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("check-config",
                       help="validate vehicle config, vehicle profile or scenario files")
    p.add_argument("files", nargs="+", metavar="FILE")
    p.set_defaults(func=_do_check_config)


def _do_check_config(args: argparse.Namespace) -> int:
    bad = 0
    for path in args.files:
        try:
            doc = read_yaml(path)
            if isinstance(doc, dict) and ("followers" in doc or "base" in doc):
                sc = load_scenario(path)
                print(f"{path}: ok (scenario {sc.name}, {len(sc.followers)} followers, "
                      f"{sc.duration:g} s)")
            elif isinstance(doc, dict) and set(doc) >= PROFILE_KEYS:
                prof = parse_profile(doc, path, Path(path).parent)
                print(f"{path}: ok (profile {prof.name}: {len(prof.used)} vehicle messages, "
                      f"channels {', '.join(prof.channels)})")
            else:
                cfg = load_config(path)
                prof, bound = vehicle_profile(cfg)
                where = ", ".join(f"{n} on {b.channel or '(default)'}" for n, b in bound.items())
                print(f"{path}: ok (vehicle {cfg.vehicle_id}, Ts = {cfg.ts:g} s, "
                      f"D = {cfg.seconds(cfg.ego.delay_ticks):g} s; profile {prof.name}, "
                      f"{where})")
        except ConfigError as err:
            bad += 1
            for line in err.problems:
                print(f"cacc: error: {line}", file=sys.stderr)
    return 2 if bad else 0
