"""``cacc deploy``: the files a vehicle PC needs besides the package, from the installed
package itself, so that the wheel is all it takes.

    cacc deploy --list                    # each shipped file and where it goes
    cacc deploy --show caccd@.service     # one of them, as shipped
    cacc deploy --root /                  # install them: units, sysusers, example configs

``--root`` installs the units into ``etc/systemd/system``, the sysusers file as
``usr/lib/sysusers.d/cacc.conf`` and the example vehicle configs into ``etc/cacc``, under the
given root (``/`` on the vehicle PC, a folder to look first). A config that is already
there is kept: it is the vehicle's. The sedan profile's configs (a car on three buses) are
listed and shown (``--show sedan/vehicle1.yaml``), to be copied under the vehicle's name.
The per-vehicle drop-in binding the CAN interfaces comes from ``cacc units CONFIG``; the
networkd alternative to ``can-up@`` (``80-can.network``) is listed and shown, never
installed on its own.
"""

from __future__ import annotations

import argparse
import shutil
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from ..errors import ConfigError


@dataclass(frozen=True)
class Shipped:
    name: str  # as --show takes it
    source: str  # under the package's data folder
    target: str | None  # under --root; None: listed, never installed
    kept: bool = False  # an existing target is the vehicle's own: never overwritten


UNITS = ("caccd@.service", "can-up@.service", "cacc-can-logger@.service")
SHIPPED = (
    *(Shipped(u, f"systemd/{u}", f"etc/systemd/system/{u}") for u in UNITS),
    Shipped("cacc.sysusers.conf", "systemd/cacc.sysusers.conf", "usr/lib/sysusers.d/cacc.conf"),
    Shipped("80-can.network", "systemd/80-can.network", None),
    *(Shipped(f"vehicle{i}.yaml", f"config/vehicle{i}.yaml", f"etc/cacc/vehicle{i}.yaml",
              kept=True) for i in range(1, 5)),
    # a car on its own buses (the sedan profile, three channels): shown, to be copied under
    # the vehicle's own name, since its channels and its plug-in are the vehicle PC's
    *(Shipped(f"sedan/{n}", f"config/sedan/{n}", None)
      for n in ("vehicle1.yaml", "vehicle1-objects.yaml", "vehicle1-tracks.yaml")),
)


def data_dir() -> Path:
    return Path(str(resources.files("cacc") / "data"))


def add_subparser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("deploy", help="the units, sysusers file and configs a vehicle PC "
                                      "needs, from the installed package")
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--list", action="store_true", help="each shipped file and where it goes")
    what.add_argument("--show", metavar="NAME", help="print one shipped file")
    what.add_argument("--root", type=Path, metavar="DIR",
                      help="install them under DIR (/ on the vehicle PC)")
    p.set_defaults(func=_do_deploy)


def find(name: str) -> Shipped:
    for s in SHIPPED:
        if s.name == name:
            return s
    raise ConfigError(f"{name}: not a shipped file; cacc deploy --list names them: "
                      + ", ".join(s.name for s in SHIPPED))


def install(root: Path) -> list[str]:
    """Every installable file under ``root``; one line per file, what was done."""
    done = []
    for s in SHIPPED:
        if s.target is None:
            continue
        target = root / s.target
        if s.kept and target.exists():
            done.append(f"kept      {target} (the vehicle's own)")
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(data_dir() / s.source, target)
        target.chmod(0o644)
        done.append(f"installed {target}")
    return done


def _do_deploy(args: argparse.Namespace) -> int:
    if args.list:
        for s in SHIPPED:
            where = f"/{s.target}" if s.target else "(not installed: shown with --show)"
            print(f"{s.name:26} {where}")
    elif args.show:
        print((data_dir() / find(args.show).source).read_text(), end="")
    else:
        print("\n".join(install(args.root)))
    return 0
