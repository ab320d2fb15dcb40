"""``cacc units CONFIG``: the systemd drop-in that brings up every CAN interface a vehicle
config binds (its profile's channels) before ``caccd@VEHICLE`` starts, and stops the
controller with them.

    cacc units /etc/cacc/vehicle1.yaml > /etc/systemd/system/caccd@vehicle1.service.d/bus.conf

Each SocketCAN interface gets ``can-up@IF`` (bitrate and bus-off restart) as a requirement
and ordering, and the controller binds to its device; a channel on another python-can
interface (a USB adapter's own driver) is named in a comment, since no ``can-up@`` applies.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..config import ChannelBinding, load_config
from ..profile_load import vehicle_profile

SOCKETCAN = ("socketcan", None)  # None: python-can's own configuration, SocketCAN here


def add_subparser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("units", help="print the systemd drop-in bringing up a vehicle's "
                                     "CAN interfaces before caccd")
    p.add_argument("config", metavar="CONFIG", help="the vehicle config (YAML)")
    p.set_defaults(func=_do_units)


def drop_in(vehicle: str, profile: str, bound: dict[str, ChannelBinding]) -> str:
    """The drop-in text for ``caccd@vehicle``."""
    kernel = [(n, b.channel) for n, b in bound.items()
              if b.interface in SOCKETCAN and b.channel]
    other = [(n, b) for n, b in bound.items() if (n, b.channel) not in kernel]
    lines = [f"# caccd@{vehicle}: profile {profile}, "
             + ", ".join(f"{n} on {b.channel or '(default)'}" for n, b in bound.items()),
             f"# Install as /etc/systemd/system/caccd@{vehicle}.service.d/bus.conf "
             "(written by cacc units)."]
    lines += [f"# {n}: {b.interface} {b.channel or '(default)'} is not a kernel SocketCAN "
              "interface: bring it up yourself" for n, b in other]
    if kernel:
        ups = " ".join(f"can-up@{ch}.service" for _n, ch in kernel)
        devices = " ".join(f"sys-subsystem-net-devices-{ch}.device" for _n, ch in kernel)
        lines += ["[Unit]", f"Requires={ups}", f"After={ups}", f"BindsTo={devices}"]
    return "\n".join(lines) + "\n"


def _do_units(args: argparse.Namespace) -> int:
    cfg = load_config(args.config)
    profile, bound = vehicle_profile(cfg)
    print(drop_in(Path(args.config).stem, profile.name, bound), end="")
    return 0
