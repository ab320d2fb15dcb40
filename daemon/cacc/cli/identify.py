"""``cacc identify LOG --config FILE``: the actuation's delay D, lag tau and gain K from a log.

LOG is a candump -L log (the bench's, the logger unit's, a vehicle's; ``.gz`` too) holding the
controller's ACC_SETPOINT frames and the IMU_ACCEL frames of one vehicle; on a vehicle profile,
one log per channel (the profile's order), the car's request and acceleration signal read
through the profile. The longest stretch
in which the controller drove the actuator is fitted (``cacc.identification``). ``--write`` puts
D (rounded to the config's tick) and tau into the config's ``vehicle`` section, keeping its
comments, and checks the config.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..config import VehicleConfig, load_config
from ..errors import ConfigError
from ..identification import (
    DELAY_MAX,
    GAIN_TOLERANCE,
    Fit,
    IdentifyError,
    Record,
    excitation_problem,
    identify,
)
from ..yamledit import set_values

GAP_TICKS = 5  # setpoints further apart than this many ticks end an engaged stretch


def add_subparser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("identify", help="fit the actuation's delay, lag and gain to a log")
    p.add_argument("log", nargs="+",
                   help="candump -L log (.log or .log.gz) with ACC_SETPOINT and IMU_ACCEL; on a "
                        "vehicle profile, one log per channel in the profile's order, the "
                        "setpoint and the acceleration read where the profile puts them")
    p.add_argument("--config", required=True, help="the vehicle's config (YAML)")
    p.add_argument("--channel", help="only frames of this CAN channel (a log of several)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="PNG", help="measured response beside the model's")
    p.add_argument("--write", action="store_true",
                   help="write D and tau into the config, then check it")
    p.set_defaults(func=_do_identify)


def read_record(path: Path, channel: str | None, ts: float,
                readers: ProfileReaders | None = None, more: tuple[Path, ...] = ()) -> Record:
    """The longest engaged stretch of setpoints and every IMU sample, times from 0; on a
    vehicle profile (``readers``), from the logs of its channels (``path``, then ``more``)."""
    import can

    from ..contract import Codec
    from ..errors import FrameError

    codec = Codec()
    readers = readers or ProfileReaders.contract(codec)
    cmd: list[tuple[float, float, bool]] = []
    meas: list[tuple[float, float]] = []
    for k, log in enumerate((path, *more)):
        if not log.exists():
            raise ConfigError(f"{log}: no such log file")
        try:
            with can.LogReader(str(log)) as reader:
                for m in reader:
                    if channel is not None and m.channel != channel:
                        continue
                    try:
                        readers.take(k, m, cmd, meas)
                    except FrameError:
                        continue
        except (OSError, ValueError, EOFError) as err:
            raise ConfigError(f"{log}: not a readable CAN log ({err})") from err
    if more:  # several channels' logs: in time order, as one log would hold them
        cmd.sort()
        meas.sort()
    if not cmd:
        raise IdentifyError(f"{path}: no ACC_SETPOINT frames"
                            + (f" on channel {channel}" if channel else "")
                            + ": identification needs the controller's setpoints")
    if not meas:
        raise IdentifyError(f"{path}: no IMU_ACCEL frames"
                            + (f" on channel {channel}" if channel else "")
                            + ": identification needs the measured acceleration")
    t, u = _engaged_stretch(cmd, ts)
    tm = np.array([x[0] for x in meas])
    start = t[0] if t.size else tm[0]
    return Record(t - start, u, tm - start, np.array([x[1] for x in meas]))


class ProfileReaders:
    """Where a vehicle's setpoints and measured acceleration are, per log (its profile's
    channel order), and how each is read: our contract's frames, or the car's own."""

    def __init__(self, setpoint: tuple[int, int], accel: tuple[int, int],
                 read_setpoint: Any, read_accel: Any) -> None:
        self.setpoint, self.accel = setpoint, accel  # (log index, frame ID)
        self.read_setpoint, self.read_accel = read_setpoint, read_accel

    @classmethod
    def contract(cls, codec: Any, on: tuple[int, int] = (0, 0)) -> ProfileReaders:
        sp, imu = codec.frame_id("ACC_SETPOINT"), codec.frame_id("IMU_ACCEL")

        def setpoint(data: bytes) -> tuple[float, bool]:
            v = codec.decode(sp, data).value
            return v.accel_cmd, v.engaged

        return cls((on[0], sp), (on[1], imu), setpoint,
                   lambda data: codec.decode(imu, data).value.long_accel)

    @classmethod
    def of(cls, profile: Any, codec: Any, wheel_radius: float) -> ProfileReaders:
        from ..profile import Contract
        from ..vehicle_codec import VehicleCodec

        channels = list(profile.channels)
        accel = profile.inputs["accel"]
        sp = profile.setpoint
        base = cls.contract(codec, (channels.index(sp.channel) if isinstance(sp, Contract)
                                    else 0, channels.index(accel.channel)
                                    if isinstance(accel, Contract) else 0))
        if not profile.used:
            return base
        vehicle = VehicleCodec(profile, wheel_radius)
        read_sp, sp_at = base.read_setpoint, base.setpoint
        if vehicle.setpoint is not None:
            ref = vehicle.setpoint.accel

            def read_sp(data: bytes) -> tuple[float, bool]:
                command, bits, _counter = vehicle.decode_setpoint(data)
                return command, bits.get("engaged", 1.0) >= 0.5

            sp_at = (channels.index(ref.channel), ref.message.frame_id)
        read_a, a_at = base.read_accel, base.accel
        if not isinstance(accel, Contract):
            ch, fid = accel.signal.channel, accel.signal.message.frame_id

            def read_a(data: bytes) -> float:
                _feed, _counter, values = vehicle.receive(ch, fid, data)
                feed = vehicle.feeds[ch][fid]
                return float(values[next(i for i, f in enumerate(feed.fields)
                                         if f.key == accel.signal.key)])

            a_at = (channels.index(ch), fid)
        return cls(sp_at, a_at, read_sp, read_a)

    def take(self, k: int, m: Any, cmd: list[tuple[float, float, bool]],
             meas: list[tuple[float, float]]) -> None:
        if (k, m.arbitration_id) == self.setpoint:
            u, engaged = self.read_setpoint(bytes(m.data))
            cmd.append((m.timestamp, u, engaged))
        elif (k, m.arbitration_id) == self.accel:
            meas.append((m.timestamp, self.read_accel(bytes(m.data))))


def _engaged_stretch(cmd: list[tuple[float, float, bool]], ts: float
                     ) -> tuple[np.ndarray, np.ndarray]:
    best: list[tuple[float, float]] = []
    run: list[tuple[float, float]] = []
    for t, u, engaged in cmd:
        if not engaged or (run and t - run[-1][0] > GAP_TICKS * ts):
            best = max(best, run, key=len)
            run = []
        if engaged:
            run.append((t, u))
    best = max(best, run, key=len)
    return np.array([x[0] for x in best]), np.array([x[1] for x in best])


def _do_identify(args: argparse.Namespace) -> int:
    from ..contract import Codec
    from ..profile import DEFAULT_PROFILE
    from ..profile_load import load_profile

    cfg = load_config(args.config)
    profile = load_profile(cfg.profile or DEFAULT_PROFILE, Path(cfg.source).parent)
    if len(args.log) != len(profile.channels):
        raise ConfigError(f"{cfg.source}: profile {profile.name} has {len(profile.channels)} "
                          f"channel(s) ({', '.join(profile.channels)}): give one log each, in "
                          f"that order (got {len(args.log)})")
    readers = ProfileReaders.of(profile, Codec(), cfg.wheel_radius)
    logs = [Path(p) for p in args.log]
    rec = read_record(logs[0], args.channel, cfg.ts, readers, tuple(logs[1:]))
    problem = excitation_problem(rec, cfg.limits.accel_min, cfg.limits.accel_max)
    if problem:
        raise IdentifyError(f"{args.log[0]}: {problem}; no fit")
    fit = identify(rec)
    written = write_config(Path(args.config), cfg, fit) if args.write else None
    if args.plot:
        from ..extras import load_plots

        load_plots("cacc identify --plot").identification_figure(fit, Path(args.plot))
    doc = summary(fit, cfg, args.log[0], written)
    if args.json:
        print(json.dumps(doc, indent=2))
    else:
        print(text(doc))
    return 0


def summary(fit: Fit, cfg: VehicleConfig, log: str, written: dict[str, Any] | None
            ) -> dict[str, Any]:
    return {
        "log": log, "config": cfg.source,
        "delay": round(fit.delay, 4), "delay_ci95": [round(x, 4) for x in fit.delay_ci],
        "tau": round(fit.tau, 4), "tau_ci95": [round(x, 4) for x in fit.tau_ci],
        "gain": round(fit.gain, 4), "gain_ci95": [round(x, 4) for x in fit.gain_ci],
        "unit_gain": fit.unit_gain, "vaf_percent": round(fit.vaf, 2),
        "residual_rms": round(fit.residual_rms, 4), "samples": fit.samples,
        "seconds": round(fit.span, 1),
        "config_has": {"delay": cfg.seconds(cfg.ego.delay_ticks), "tau": cfg.ego.tau},
        "written": written,
    }


def text(d: dict[str, Any]) -> str:
    lines = [
        f"{d['log']}: {d['samples']} IMU samples over {d['seconds']:g} s "
        f"(from {DELAY_MAX:g} s after the controller engaged)",
        f"  D   = {d['delay']:.4f} s    95 % [{d['delay_ci95'][0]:.4f}, {d['delay_ci95'][1]:.4f}]"
        f"   (config: {d['config_has']['delay']:g} s)",
        f"  tau = {d['tau']:.4f} s    95 % [{d['tau_ci95'][0]:.4f}, {d['tau_ci95'][1]:.4f}]"
        f"   (config: {d['config_has']['tau']:g} s)",
        f"  K   = {d['gain']:.4f}      95 % [{d['gain_ci95'][0]:.4f}, {d['gain_ci95'][1]:.4f}]",
        f"  fit: {d['vaf_percent']:.2f} % of the variance accounted for, residual RMS "
        f"{d['residual_rms']:.4f} m/s^2",
    ]
    if not d["unit_gain"]:
        lines.append(f"  warning: K differs from 1 by more than {GAIN_TOLERANCE:g}: the paper's "
                     "model (and this controller's predictor) assumes unit gain")
    w = d["written"]
    if w:
        lines.append(f"wrote {w['config']}: vehicle.delay {w['delay']:g} s (identified "
                     f"{d['delay']:.4f} s, rounded to the {w['ts']:g} s tick by "
                     f"{w['rounding']:+.4f} s), vehicle.tau {w['tau']:g} s; config check: ok")
    return "\n".join(lines)


def write_config(path: Path, cfg: VehicleConfig, fit: Fit) -> dict[str, Any]:
    """D (on the tick) and tau into ``vehicle:`` of ``path``, every comment kept; the
    config must check afterwards, or the file is left as it was."""
    ticks = max(0, round(fit.delay / cfg.ts))
    delay = round(ticks * cfg.ts, 9)
    tau = float(f"{fit.tau:.4g}")
    old = set_values(path, {"vehicle": {"tau": f"{tau:g}", "delay": f"{delay:g}"}})
    try:
        load_config(path)
    except ConfigError:
        path.write_text(old, encoding="utf-8")
        raise
    return {"config": str(path), "delay": delay, "tau": tau, "ts": cfg.ts,
            "rounding": round(delay - fit.delay, 4)}
