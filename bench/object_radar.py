"""An object radar's cost per cycle beside the single-target radar's, in the same run.

    python bench/object_radar.py [--cycles 2000] [--rounds 5] [--json FILE]

The daemon's radar input (``caccd.inputs.Inputs``, the frames it would get from the bus,
decoded, checked and, for the object radar, assembled and the in-path target chosen) and
the tick's sample of it. Cases: the sedan's single-target frame (``RADAR_TRACK``, one a
tick), and the sedan-objects profile's ARS408-class list with 0, 16 and 64 objects a
cycle (a header and one frame per object; one of them is the in-path lead, the others
clutter beside and ahead of it). Timed per cycle: every frame of the cycle handled, then
one sample. The object radar's cycle (50 ms) comes as one burst, so its whole cost falls
into one tick: that is the per-tick figure. Target: 64 objects within 20 % of the 10 ms
tick (2 ms). The cases alternate, ``rounds`` times; each keeps its fastest round by the
median, so a slow hour of the host spoils all or none.
"""

from __future__ import annotations

import argparse
import math
import platform
import time
from pathlib import Path
from typing import Any

import numpy as np
from result_records import ObjectRadarCase, ObjectRadarResult, Spread

from cacc import records

OBJECT_COUNTS = (0, 16, 64)
TICK_US = 10_000.0  # the 10 ms tick (Table 3)
TARGET_SHARE = 0.20  # of the tick a 64-object cycle may take


def rig(config: str) -> tuple[Any, Any, Any]:
    """Inputs on a profile's config, its VehicleCodec, and the wheel frame that gives
    it its own speed."""
    from cacc.config import load_config
    from cacc.contract import Codec, WheelSpeed
    from cacc.control import PredecessorHistory
    from cacc.profile_load import vehicle_profile
    from cacc.scenario import scenario_dir
    from cacc.vehicle_codec import VehicleCodec
    from caccd.inputs import Inputs

    cfg = load_config(scenario_dir().parent / "sedan" / config)
    profile, _bindings = vehicle_profile(cfg)
    vc = VehicleCodec(profile, cfg.wheel_radius)
    inputs = Inputs(cfg, Codec(), PredecessorHistory(15), profile, vc)
    for key, signals in vc.signals_for({"speed": WheelSpeed(20.0 / cfg.wheel_radius)}).items():
        inputs.on_frame(vc.codecs[key].frame_id, vc.codecs[key].encode(signals, 0), 0.0, key[0])
    return inputs, vc, cfg


def lead_spacing(k: int) -> float:
    """m to the lead at cycle k: a slow swing about 30 m, never a jump."""
    return 30.0 + 2.0 * math.sin(2 * math.pi * k / 400)


def object_cycles(vc: Any, n_objects: int, n: int, first: int
                  ) -> list[list[tuple[int, bytes]]]:
    """Cycles ``first``.. of ``n_objects`` objects: the lead in the lane, the rest clutter."""
    from cacc.objects import Motion, RadarObject

    rng = np.random.default_rng(1)
    out = []
    for k in range(first, first + n):
        objs = [RadarObject(1, lead_spacing(k), 0.0, 0.0, 0.0, Motion.MOVING)][:n_objects]
        for j in range(1, n_objects):
            side = float(rng.choice([-1.0, 1.0]))
            objs.append(RadarObject(10 + j, float(rng.uniform(5.0, 150.0)),
                                    side * float(rng.uniform(2.6, 12.0)),
                                    float(rng.uniform(-25.0, 5.0)), 0.0,
                                    Motion.STATIONARY if j % 3 else Motion.MOVING))
        out.append(vc.objects.encode(objs, k))
    return out


def track_cycles(vc: Any, _count: int, n: int, first: int) -> list[list[tuple[int, bytes]]]:
    from cacc.contract import RadarTarget

    out = []
    for k in range(first, first + n):
        (_ch, fid, data), = vc.encode_inputs({"radar": RadarTarget(True, lead_spacing(k),
                                                                    0.0, 1)},
                                             {"RADAR_TRACK": k % 15})
        out.append([(fid, data)])
    return out


def timed(inputs: Any, cycles: list[list[tuple[int, bytes]]], period: float, first: int
          ) -> np.ndarray:
    """us per cycle: its frames handled, then one sample."""
    from caccd.inputs import sample_inputs

    out = np.empty(len(cycles))
    for k, frames in enumerate(cycles):
        now = 1.0 + (first + k) * period
        t0 = time.perf_counter()
        for fid, data in frames:
            inputs.on_frame(fid, data, now, "radar")
        sample_inputs(inputs, k, 0, now, None)
        out[k] = (time.perf_counter() - t0) * 1e6
    return out


def spread(x: np.ndarray) -> Spread:
    return Spread(float(np.percentile(x, 50)), float(np.percentile(x, 99)), float(x.max()))


def measure(n: int, rounds: int) -> list[ObjectRadarCase]:
    # case -> (objects, its inputs and codec, its cycles' maker, the radar's period)
    cases: dict[str, tuple[int, Any, Any, Any, float]] = {}
    inputs, vc, _cfg = rig("vehicle1.yaml")
    cases["single target (RADAR_TRACK)"] = (1, inputs, vc, track_cycles, 0.01)
    for count in OBJECT_COUNTS:
        inputs, vc, _cfg = rig("vehicle1-objects.yaml")
        cases[f"object list, {count} objects"] = (count, inputs, vc, object_cycles, 0.05)
    best: dict[str, np.ndarray] = {}
    frames: dict[str, int] = {}
    for r in range(rounds):
        for name, (count, inputs, vc, make, period) in cases.items():
            cycles = make(vc, count, n, r * n)  # each round goes on where the last stopped
            x = timed(inputs, cycles, period, r * n)
            if name not in best or np.median(x) < np.median(best[name]):
                best[name] = x
            frames[name] = len(cycles[0])
            # every cycle was taken, and the lead (ID 1) is the target whenever it is there
            assert inputs.radar.fresh(1.0 + ((r + 1) * n - 1) * period), name
            assert inputs.radar.value.target_id == (1 if count else 0), name
    return [ObjectRadarCase(name, cases[name][0], frames[name], spread(x),
                            float(np.percentile(x, 99)) / TICK_US * 100.0)
            for name, x in best.items()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cycles", type=int, default=2000)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--json")
    args = ap.parse_args()
    rows = measure(args.cycles, args.rounds)
    print(f"{'case':32} {'frames':>6} {'p50 us':>8} {'p99 us':>8} {'max us':>8} "
          f"{'p99 of tick':>11}")
    for r in rows:
        print(f"{r.case:32} {r.frames:6d} {r.cycle_us.p50:8.1f} {r.cycle_us.p99:8.1f} "
              f"{r.cycle_us.max:8.1f} {r.tick_share_p99_percent:10.2f}%")
    big = next(r for r in rows if r.objects == max(OBJECT_COUNTS) and "object" in r.case)
    ok = big.cycle_us.p99 <= TARGET_SHARE * TICK_US
    print(f"target: {max(OBJECT_COUNTS)} objects a cycle within {TARGET_SHARE:.0%} of the "
          f"{TICK_US / 1000:g} ms tick: p99 {big.cycle_us.p99:.0f} us, "
          f"{'met' if ok else 'MISSED'}")
    if args.json:
        records.write(ObjectRadarResult(platform.node(), TICK_US, TARGET_SHARE * 100.0, rows,
                                        ok), Path(args.json))


if __name__ == "__main__":
    main()
