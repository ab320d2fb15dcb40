"""A vehicle profile's per-tick cost beside the default profile's, in the same run.

    python bench/profile_tick.py [--ticks 3000] [--rounds 5] [--json FILE]

For each profile a Service on the bench relay's channels (one per logical channel, as in
``cacc bench``), engaged in CACC, is fed one cycle of its sensor frames a tick (built ahead
by the bench's own wiring: the sedan's are the car's frames with their checksums) and
ticks; timed: the frames handled plus the tick (``cycle``), and the tick alone (sample,
step, encode, send). The profiles alternate, ``rounds`` times; each keeps its fastest
round (by the cycle's median), so a slow hour of the host spoils both or neither. Target:
the realistic profile (sedan) costs at most 20 % more than the default.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import platform
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from result_records import ProfileCase, ProfileTickResult, Spread

from cacc import records

PROFILES = ("default", "sedan")
WARM = 50  # ticks before timing: engaged, histories full


def spread(x: np.ndarray) -> Spread:
    return Spread(float(np.percentile(x, 50)), float(np.percentile(x, 99)), float(x.max()))


@contextlib.contextmanager
def service(profile: str) -> Iterator[tuple[Any, Any, Any]]:
    """A Service on profile ``profile``'s channels of a relay started for it, the wiring
    that makes its frames, and the config."""
    import can

    from cacc.config import ChannelBinding, load_config
    from cacc.control import build_controller
    from cacc.profile_load import vehicle_profile
    from cacc.scenario import scenario_dir
    from cacc_hil.bus.buses import bring_up
    from cacc_hil.world.wiring import Wiring, follower_profile
    from caccd.service import Service

    base = load_config(scenario_dir().parent / "vehicle2.yaml")  # the longest delays
    base = dataclasses.replace(base, profile=profile)
    logical = list(follower_profile(base).channels)
    with contextlib.ExitStack() as held:
        relay = bring_up([f"p{k}" for k in range(len(logical))], prefer="relay")
        held.callback(relay.close)
        cfg = dataclasses.replace(base, channels={
            lg: ChannelBinding(relay.interface, ch) for lg, ch in zip(logical, relay.channels,
                                                                      strict=True)})
        prof, bindings = vehicle_profile(cfg)
        buses = {n: can.Bus(interface=b.interface, channel=b.channel)
                 for n, b in bindings.items()}
        for b in buses.values():
            held.callback(b.shutdown)
        main = next(iter(buses.values()))
        yield (Service(cfg, build_controller(cfg), main, profile=prof, buses=buses),
               Wiring.of(cfg), cfg)


def cycles(wiring: Any, cfg: Any, n: int) -> list[list[tuple[str | None, Any]]]:
    """Each tick's frames, (logical channel or None on a one-channel profile, frame)."""
    import can

    from cacc.contract import Codec, DriverHmi, ImuAccel, RadarTarget, V2vState, WheelSpeed

    codec, one = Codec(), len(wiring.channels) == 1
    out = []
    for k in range(n):
        frames: list[tuple[str | None, Any]] = []
        values = {"RADAR_TARGET": RadarTarget(True, 30.0 + 0.001 * (k % 100), 0.0),
                  "WHEEL_SPEED": WheelSpeed(20.0 / cfg.wheel_radius),
                  "IMU_ACCEL": ImuAccel(0.01 * (k % 7)), "V2V_IN": V2vState(k % 256, 20.0,
                                                                            0.0, 0.0)}
        if k % 2 == 0:  # the HMI's 20 ms, as the bench sends it
            values["DRIVER_HMI"] = DriverHmi(k > 5, False, False, 0.0)
        for name, v in values.items():
            if wiring.mapped(name):
                wiring.stage(name, v)
                continue
            ch = None if one else wiring.channels[wiring.contract_on[name]]
            frames.append((ch, codec.message(name, codec.encode(name, v, k))))
        if wiring.staged:
            for kk, msg, signals in wiring.due():
                c = wiring.vehicle.codecs[(wiring.channels[kk], msg)]
                frames.append((wiring.channels[kk], can.Message(
                    arbitration_id=c.frame_id, data=c.encode(signals, k), is_extended_id=False)))
        out.append(frames)
    return out


def one_round(profile: str, ticks: int) -> tuple[ProfileCase, np.ndarray]:
    with service(profile) as (svc, wiring, cfg):
        feed = cycles(wiring, cfg, ticks + WARM)
        cycle, tick = np.empty(ticks), np.empty(ticks)
        now = time.monotonic()
        for k in range(ticks + WARM):
            t0 = time.perf_counter()
            for ch, m in feed[k]:
                svc.on_message(m, ch)
            t1 = time.perf_counter()
            now += cfg.ts
            svc.advance(1, now)
            t2 = time.perf_counter()
            if k >= WARM:
                cycle[k - WARM], tick[k - WARM] = (t2 - t0) * 1e6, (t2 - t1) * 1e6
        assert svc.state.mode.name == "CACC", f"{profile}: not engaged ({svc.state.mode})"
        frames = sum(len(f) for f in feed[WARM:]) / ticks
        return ProfileCase(profile, len(svc.buses), round(frames, 2), spread(cycle),
                           spread(tick)), cycle


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--ticks", type=int, default=3000)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--json")
    args = ap.parse_args()
    best: dict[str, ProfileCase] = {}
    for _ in range(args.rounds):
        for p in PROFILES:
            case, _cycle = one_round(p, args.ticks)
            if p not in best or case.cycle_us.p50 < best[p].cycle_us.p50:
                best[p] = case
    d, s = best["default"], best["sedan"]
    result = ProfileTickResult(platform.platform(), "relay", args.ticks, args.rounds,
                               [d, s], s.cycle_us.p50 / d.cycle_us.p50,
                               s.tick_us.p50 / d.tick_us.p50)
    for c in result.cases:
        print(f"{c.profile:8s} {c.channels} channels, {c.frames_in:.1f} frames a tick: "
              f"cycle p50/p99 {c.cycle_us.p50:6.1f} / {c.cycle_us.p99:6.1f} us, tick "
              f"{c.tick_us.p50:6.1f} / {c.tick_us.p99:6.1f} us")
    print(f"sedan / default: cycle {result.cycle_ratio:.3f}, tick {result.tick_ratio:.3f} "
          "(target <= 1.20)")
    if args.json:
        records.write(result, Path(args.json))


if __name__ == "__main__":
    main()
