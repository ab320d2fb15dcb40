"""``cacc monitor``: a live view of the platoon from its buses, or a recording replayed.

    cacc monitor --channel vcan1 --channel vcan2 ...      # live, one contract channel each
    cacc monitor --log out/bench-paper-5/logs/vcan*.log --speed 5   # a recording, 5x
    cacc monitor --channel vcan1 --config config/vehicle1.yaml      # with its desired spacing
    cacc monitor --log out/bench-sedan/logs/vcan1*.log --config config/sedan/vehicle1.yaml
                                                   # a car's own frames, through its profile

One row per vehicle (its channel, or with a config naming a vehicle profile the profile's
channels, the car's own frames decoded and checked through it): mode and the reason code
of its last change, spacing (and, given the vehicle's config, the desired spacing), time
gap, speed, acceleration, setpoint, V2V age, bad, repeated and lost frames, the daemon's
wake p99 and overruns, a trace; the string-stability ratios; every mode change in order,
with its code.
The terminal UI needs the ``monitor`` extra (textual); the daemon never loads it.
"""

from __future__ import annotations

import argparse
import importlib
import re
from pathlib import Path

import can

from ..config import VehicleConfig, load_config
from ..errors import BusError, ConfigError
from ..extras import missing_extra
from ..platoon_view import PlatoonView, bus_names
from ..recording import ReplayClock, merged


def add_subparser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("monitor", help="a live view of the platoon from its buses, or a "
                                       "recording replayed")
    p.add_argument("--channel", action="append", default=[], metavar="CH",
                   help="a vehicle's channel, vehicle 1 first (live; with --log: only these)")
    p.add_argument("--interface", default="socketcan", help="python-can interface (live)")
    p.add_argument("--log", action="append", default=[], type=Path, metavar="FILE",
                   help="candump -L recordings (.log, .log.gz), merged by timestamp")
    p.add_argument("--config", action="append", default=[], type=Path, metavar="FILE",
                   help="each vehicle's config, in the vehicles' order: its desired spacing "
                        "and spacing error")
    p.add_argument("--speed", type=float, default=1.0, metavar="K",
                   help="replay K times faster than real time")
    p.set_defaults(func=_do_monitor)


def natural(name: str) -> tuple[object, ...]:
    """vcan2 before vcan10."""
    return tuple(int(x) if x.isdigit() else x for x in re.split(r"(\d+)", name))


def _app_module() -> object:
    try:
        return importlib.import_module("cacc.monitor_app")
    except ModuleNotFoundError as err:
        raise missing_extra("cacc monitor", err) from None


def _do_monitor(args: argparse.Namespace) -> int:
    if not args.log and not args.channel:
        raise ConfigError("cacc monitor: give --channel CH (live) or --log FILE (a recording)")
    if args.speed <= 0:
        raise ConfigError(f"--speed {args.speed:g}: must be > 0")
    ui = _app_module()
    if args.log:
        frames = merged(args.log)
        configs = [load_config(p) for p in args.config]
        seen = sorted({f[0] for f in frames}, key=natural)
        channels = args.channel or vehicle_channels(seen, configs)
        if not channels:
            raise ConfigError(f"{', '.join(map(str, args.log))}: no frames to replay")
        view = PlatoonView(channels, configs=_configs(args, channels))
        buses = set(view.buses)
        clock = ReplayClock([f for f in frames if f[0] in buses], speed=args.speed)
        app = ui.MonitorApp(view, ui.replay_source(clock), clock,  # type: ignore[attr-defined]
                            title=f"cacc monitor: {len(args.log)} recording(s)")
        app.run()
        return 0
    return _live(ui, args)


def vehicle_channels(seen: list[str], configs: list[VehicleConfig]) -> list[str]:
    """The vehicles' first channels among the buses a recording has: without configs every
    bus is a vehicle; with them, a bus that is another's profile channel (vcan1-radar
    beside vcan1, as the bench names them) belongs to that vehicle."""
    if not configs:
        return seen
    out: list[str] = []
    taken: set[str] = set()
    for name in seen:
        if name in taken:
            continue
        cfg = configs[min(len(out), len(configs) - 1)]
        out.append(name)
        taken.update(bus_names(cfg, name))
    return out


def _configs(args: argparse.Namespace, channels: list[str]) -> list[VehicleConfig] | None:
    if not args.config:
        return None
    if len(args.config) != len(channels):
        raise ConfigError(f"--config: {len(args.config)} configs for {len(channels)} vehicles "
                          f"({', '.join(channels)}); give one per vehicle, in their order")
    return [load_config(p) for p in args.config]


def _live(ui: object, args: argparse.Namespace) -> int:
    buses = []
    try:
        readers = ui.Readers()  # type: ignore[attr-defined]
        view = PlatoonView(list(args.channel), configs=_configs(args, args.channel))
        for ch in view.buses:  # each vehicle's, with a profile all of its channels
            try:
                buses.append(can.Bus(interface=args.interface, channel=ch))
            except (can.CanError, OSError, ValueError, ImportError) as err:
                raise BusError(f"cannot open {args.interface} channel {ch}: {err}") from None
            readers.readers[ch] = ui.bus_reader(buses[-1], ch)  # type: ignore[attr-defined]
        app = ui.MonitorApp(view, readers,  # type: ignore[attr-defined]
                            title=f"cacc monitor: live on {args.interface}")
        app.run()
    finally:
        for b in buses:
            b.shutdown()
    return 0
