"""``cacc check-config FILE...``: validate vehicle configs or scenarios, one line per problem."""

from __future__ import annotations

import argparse
import sys

from ..config import load_config
from ..errors import ConfigError
from ..scenario import load_scenario
from ..schema import read_yaml


def add_subparser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("check-config", help="validate vehicle config or scenario files")
    p.add_argument("files", nargs="+", metavar="FILE")
    p.set_defaults(func=_do_check_config)


def _do_check_config(args: argparse.Namespace) -> int:
    bad = 0
    for path in args.files:
        try:
            doc = read_yaml(path)
            if isinstance(doc, dict) and "followers" in doc:
                sc = load_scenario(path)
                print(f"{path}: ok (scenario {sc.name}, {len(sc.followers)} followers, "
                      f"{sc.duration:g} s)")
            else:
                cfg = load_config(path)
                print(f"{path}: ok (vehicle {cfg.vehicle_id}, Ts = {cfg.ts:g} s, "
                      f"D = {cfg.seconds(cfg.ego.delay_ticks):g} s)")
        except ConfigError as err:
            bad += 1
            for line in err.problems:
                print(f"cacc: error: {line}", file=sys.stderr)
    return 2 if bad else 0
