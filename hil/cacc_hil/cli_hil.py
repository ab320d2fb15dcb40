"""``cacc hil --scenario FILE --interface remote --channel URL [--channel URL ...]``."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from cacc.errors import BusError
from cacc.scenario import load_scenario, with_profile


def add_subparser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("hil", help="emulate a scenario's vehicles on their CAN buses")
    p.add_argument("--scenario", required=True, help="scenario name or YAML path")
    p.add_argument("--interface", default="socketcan", help="python-can interface")
    p.add_argument("--channel", action="append", required=True,
                   help="one per follower, in order (vehicle 1 first); a follower whose "
                        "profile has several channels: its buses comma-separated, in the "
                        "profile's order")
    p.add_argument("--profile", metavar="NAME|FILE",
                   help="every follower on this vehicle profile (else their configs')")
    p.add_argument("--out", help="write hil.json and hil_trajectories.npz here")
    p.add_argument("--time-scale", type=float, default=1.0, metavar="K",
                   help="K wall seconds per scenario second (slow emulated machines)")
    p.add_argument("--sched-fifo", type=int, metavar="PRIORITY",
                   help="run the HIL under SCHED_FIFO (needs CAP_SYS_NICE): the plant keeps "
                        "its step when the daemons load every CPU")
    p.set_defaults(func=_do_hil)


def _do_hil(args: argparse.Namespace) -> int:
    import can

    from cacc_hil.hil import run_hil

    sc = with_profile(load_scenario(args.scenario), args.profile)
    if len(args.channel) != len(sc.followers):
        raise BusError(f"{sc.name} has {len(sc.followers)} followers: give as many "
                       f"--channel (got {len(args.channel)})")
    if args.sched_fifo is not None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(args.sched_fifo))
        except OSError as err:
            raise BusError(f"--sched-fifo {args.sched_fifo}: refused ({err.strerror}); "
                           "run as root or with CAP_SYS_NICE") from err
    try:
        return run_hil(sc, args.interface, [c.split(",") for c in args.channel],
                       Path(args.out) if args.out else None, args.time_scale)
    except (OSError, can.CanError, ValueError) as err:
        raise BusError(f"cannot open the HIL's buses: {err}") from err
