"""``caccd --config FILE``: the CACC controller daemon.

Start-up: load and validate the config, compute the gains once, run the stability gate, open
the bus, apply the real-time settings, then tick until SIGTERM/SIGINT.
"""

from __future__ import annotations

import argparse
import asyncio
import errno
import logging
import sys
import traceback
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import can

from cacc.config import ChannelBinding, VehicleConfig, load_config
from cacc.contract import Codec
from cacc.control import Controller, build_controller
from cacc.errors import BusError, CaccError, ConfigError, StabilityError
from cacc.gate import StabilityReport, assess
from cacc.profile import Contract, Profile
from cacc.profile_load import vehicle_profile
from cacc.vehicle_codec import VehicleCodec

from . import logs, rt
from .logs import event
from .service import Service

VCAN_HINT = ("create it with: sudo modprobe vcan && sudo ip link add dev {ch} type vcan && "
             "sudo ip link set up {ch}")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="caccd", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", required=True, help="vehicle configuration (YAML)")
    p.add_argument("--interface", help="python-can interface, overrides bus.interface")
    p.add_argument("--channel", help="CAN channel, overrides bus.channel (a one-channel "
                                     "profile's)")
    p.add_argument("--profile", metavar="NAME|FILE",
                   help="vehicle profile, overrides the config's profile:")
    p.add_argument("--bind", action="append", default=[], metavar="LOGICAL=CHANNEL",
                   help="bind the profile's logical channel to a CAN channel (repeatable), "
                        "overrides channels:")
    p.add_argument("--allow-unstable", action="store_true",
                   help="start even if the config is not vehicle- or string-stable")
    p.add_argument("--time-scale", type=float, default=1.0, metavar="K",
                   help="run K times slower than real time (K >= 1), clock included: only for "
                        "emulated test machines too slow for real time, never on a vehicle")
    p.add_argument("--check", action="store_true",
                   help="check the config, its profile and bindings, the gains and the "
                   "stability gate, print one line and exit; opens no bus")
    p.add_argument("--log-level", choices=("DEBUG", "INFO", "WARNING", "ERROR"))
    p.add_argument("--debug", action="store_true", help="tracebacks on errors")
    return p


def receive_ids(profile: Profile, codec: Codec, vehicle: VehicleCodec | None
                ) -> dict[str, list[tuple[int, bool]]]:
    """Each channel's received frames, (frame ID, extended): the buses' filters."""
    out: dict[str, list[tuple[int, bool]]] = {name: [] for name in profile.channels}
    for mapping in profile.inputs.values():
        if isinstance(mapping, Contract):
            out[mapping.channel].append((codec.frame_id(mapping.message), False))
    for name in out:
        out[name] += vehicle.received_ids(name) if vehicle is not None else []
    return out


def open_bus(binding: ChannelBinding, receive: list[tuple[int, bool]],
             logical: str = "vehicle") -> can.BusABC:
    """The bus of one logical channel; python-can's own config fills in what it leaves
    out, and the binding's options are passed as they are."""
    kwargs: dict[str, Any] = dict(binding.options)
    kwargs["can_filters"] = [
        {"can_id": i, "can_mask": 0x1FFFFFFF if ext else 0x7FF, "extended": ext}
        for i, ext in receive]
    if binding.interface:
        kwargs["interface"] = binding.interface
    if binding.channel:
        kwargs["channel"] = binding.channel
    where = (f"{binding.interface or '(python-can config)'} channel "
             f"{binding.channel or '(default)'} (logical channel {logical})")
    try:
        return can.Bus(**kwargs)
    except OSError as err:
        if err.errno == errno.ENODEV:
            raise BusError(f"cannot open {where}: no such device; "
                           + VCAN_HINT.format(ch=binding.channel)) from err
        if err.errno == errno.EAFNOSUPPORT:
            raise BusError(f"cannot open {where}: this kernel has no SocketCAN (AF_CAN)") from err
        raise BusError(f"cannot open {where}: {err.strerror or err}") from err
    except (can.CanError, ValueError, ImportError, ConnectionError) as err:
        raise BusError(f"cannot open {where}: {err}") from err


def _bindings(given: list[str], cfg: VehicleConfig) -> dict[str, ChannelBinding]:
    """``--bind LOGICAL=CHANNEL`` options as channel bindings (bus.interface, or
    --interface, as their interface)."""
    out = {}
    for item in given:
        logical, sep, channel = item.partition("=")
        if not sep or not logical or not channel:
            raise ConfigError(f"--bind {item!r}: give LOGICAL=CHANNEL, e.g. radar=can1")
        old = cfg.channels.get(logical)
        out[logical] = ChannelBinding(old.interface if old else cfg.interface, channel,
                                      old.options if old else ())
    return out


@dataclass(frozen=True)
class Checked:
    """A config that passed every start-up check that needs no bus."""

    cfg: VehicleConfig
    profile: Profile
    bindings: dict[str, ChannelBinding]
    ctrl: Controller
    report: StabilityReport


def check(args: argparse.Namespace) -> Checked:
    """The config loaded with the command line's overrides, its profile and bindings,
    the gains computed once and the stability gate passed (or allowed)."""
    if not 1.0 <= args.time_scale <= 100.0:
        raise ConfigError(f"--time-scale: {args.time_scale}: must be between 1 and 100")
    cfg = load_config(args.config)
    if args.interface:
        cfg = replace(cfg, interface=args.interface, channels={
            n: replace(b, interface=args.interface) for n, b in cfg.channels.items()})
    if args.profile:
        given = Path(args.profile)
        cfg = replace(cfg, profile=str(given.resolve()) if given.suffix in (".yaml", ".yml")
                      else args.profile)
    if args.channel:
        if cfg.channels:
            raise ConfigError(f"--channel: {cfg.source} binds its profile's channels "
                              "(channels:): change them there, or give --bind")
        cfg = replace(cfg, channel=args.channel)
    cfg = replace(cfg, channels={**cfg.channels, **_bindings(args.bind, cfg)})
    profile, bindings = vehicle_profile(cfg)
    logs.setup(args.log_level or cfg.log_level)
    ctrl = build_controller(cfg)
    report = assess(cfg, with_ts_limit=False)
    event(logging.INFO, "stability", spectral_radius=report.spectral_radius,
          sup_gain=report.sup_gain, method=report.method, tolerance=report.tolerance,
          above_one=f"{max(0.0, report.sup_gain - 1.0):.2e}",
          tustin_sup_gain=report.tustin_sup_gain,
          vehicle_stable=report.vehicle_stable, string_stable=report.string_stable)
    if not report.stable:
        what = ", ".join(w for w, ok in (("vehicle", report.vehicle_stable),
                                          ("string", report.string_stable)) if not ok)
        text = (f"{cfg.source}: not {what}-stable (spectral radius "
                f"{report.spectral_radius:.4f}, sup|G| {report.sup_gain:.4f})")
        if not args.allow_unstable:
            raise StabilityError(text + "; fix the gains, or pass --allow-unstable on a bench")
        event(logging.CRITICAL, "UNSTABLE_CONFIG_ALLOWED", detail=text)
    return Checked(cfg, profile, bindings, ctrl, report)


def checked_line(c: Checked) -> str:
    """``--check``'s one line: what would run, and on which channels."""
    on = ", ".join(f"{n} on {b.interface or 'socketcan'} {b.channel}"
                   for n, b in c.bindings.items())
    stable = "stable" if c.report.stable else "NOT stable, allowed"
    return (f"caccd: {c.cfg.source}: ok (profile {c.profile.name}: {on}; {stable}, spectral "
            f"radius {c.report.spectral_radius:.4f}, sup|G| {c.report.sup_gain:.6f})")


def start(c: Checked, time_scale: float) -> Service:
    cfg, profile, bindings, ctrl = c.cfg, c.profile, c.bindings, c.ctrl
    codec = Codec()
    vehicle = VehicleCodec(profile, cfg.wheel_radius) if profile.used else None
    buses: dict[str, can.BusABC] = {}
    try:
        for name, frames in receive_ids(profile, codec, vehicle).items():
            buses[name] = open_bus(bindings[name], frames, name)
    except BusError:
        for opened in buses.values():
            opened.shutdown()
        raise
    setpoint = profile.setpoint
    main = setpoint.channel if isinstance(setpoint, Contract) else setpoint.accel.channel
    event(logging.INFO, "gains", ego_terms=ctrl.ego_len, predecessor_terms=ctrl.pred_len,
          K=" ".join(f"{x:.5g}" for x in ctrl.cacc.K))
    rt.apply(cfg)
    service = Service(cfg, ctrl, buses[main], codec, time_scale=time_scale,
                      profile=profile, buses=buses)
    rt.freeze_gc(cfg)
    rt.lock_memory(cfg)
    return service


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logs.setup(args.log_level or "INFO")
    try:
        checked = check(args)
        if args.check:
            print(checked_line(checked))
            return 0
        service = start(checked, args.time_scale)
    except CaccError as err:
        if args.debug:
            traceback.print_exception(err)
        lines = err.problems if isinstance(err, ConfigError) else [str(err)]
        for line in lines:
            print(f"caccd: error: {line}", file=sys.stderr)
        return 2 if isinstance(err, ConfigError) else 1
    try:
        asyncio.run(service.run())
    finally:
        for bus in service.buses.values():
            bus.shutdown()
    if service.failure is not None:
        print(f"caccd: error: {service.failure}; stopped (systemd's Restart=on-failure "
              "starts it again)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
