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
from dataclasses import replace
from typing import Any

import can

from cacc.config import VehicleConfig, load_config
from cacc.contract import Codec
from cacc.control import build_controller
from cacc.errors import BusError, CaccError, ConfigError, StabilityError
from cacc.gate import assess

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
    p.add_argument("--channel", help="CAN channel, overrides bus.channel")
    p.add_argument("--allow-unstable", action="store_true",
                   help="start even if the config is not vehicle- or string-stable")
    p.add_argument("--time-scale", type=float, default=1.0, metavar="K",
                   help="run K times slower than real time (K >= 1), clock included: only for "
                        "emulated test machines too slow for real time, never on a vehicle")
    p.add_argument("--log-level", choices=("DEBUG", "INFO", "WARNING", "ERROR"))
    p.add_argument("--debug", action="store_true", help="tracebacks on errors")
    return p


def open_bus(cfg: VehicleConfig, receive_ids: list[int]) -> can.BusABC:
    """The bus named by the config; python-can's own config fills in what it leaves out."""
    kwargs: dict[str, Any] = {
        "can_filters": [{"can_id": i, "can_mask": 0x7FF, "extended": False}
                        for i in receive_ids],
    }
    if cfg.interface:
        kwargs["interface"] = cfg.interface
    if cfg.channel:
        kwargs["channel"] = cfg.channel
    where = f"{cfg.interface or '(python-can config)'} channel {cfg.channel or '(default)'}"
    try:
        return can.Bus(**kwargs)
    except OSError as err:
        if err.errno == errno.ENODEV:
            raise BusError(f"cannot open {where}: no such device; "
                           + VCAN_HINT.format(ch=cfg.channel)) from err
        if err.errno == errno.EAFNOSUPPORT:
            raise BusError(f"cannot open {where}: this kernel has no SocketCAN (AF_CAN)") from err
        raise BusError(f"cannot open {where}: {err.strerror or err}") from err
    except (can.CanError, ValueError, ImportError, ConnectionError) as err:
        raise BusError(f"cannot open {where}: {err}") from err


def start(args: argparse.Namespace) -> Service:
    if not 1.0 <= args.time_scale <= 100.0:
        raise ConfigError(f"--time-scale: {args.time_scale}: must be between 1 and 100")
    cfg = load_config(args.config)
    if args.interface:
        cfg = replace(cfg, interface=args.interface)
    if args.channel:
        cfg = replace(cfg, channel=args.channel)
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
    codec = Codec()
    me = codec.sender("ACC_SETPOINT")  # this daemon's node in the DBC
    bus = open_bus(cfg, [codec.frame_id(n) for n in codec.received_by(me)])
    event(logging.INFO, "gains", ego_terms=ctrl.ego_len, predecessor_terms=ctrl.pred_len,
          K=" ".join(f"{x:.5g}" for x in ctrl.cacc.K))
    rt.apply(cfg)
    service = Service(cfg, ctrl, bus, codec, time_scale=args.time_scale)
    rt.freeze_gc(cfg)
    rt.lock_memory(cfg)
    return service


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logs.setup(args.log_level or "INFO")
    try:
        service = start(args)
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
        service.bus.shutdown()
    if service.failure is not None:
        print(f"caccd: error: {service.failure}; stopped (systemd's Restart=on-failure "
              "starts it again)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
