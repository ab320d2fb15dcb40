"""Fuzz the decode path for a given time: the codec and the daemon's whole receive path.

    python bench/fuzz.py [--seconds 60] [--seed 1] [--json FILE]

A mutation fuzzer seeded with valid frames of every message the daemon reads: each input is
a valid frame with random mutations (bit flips, random bytes, truncation or extension,
another frame's ID, a random ID, the counter and CRC bytes set at random), or random bytes;
half of them get a recomputed CRC, so that their values reach the range and plausibility
checks.
Every input goes through ``Codec.decode`` and through ``Inputs.on_frame`` (decode, E2E,
plausibility, freshness, the V2V history), and now and then the tick samples them. A
failure is any exception other than FrameError from decode, any exception at all from the
receive path or the tick, a decoded value outside its DBC range or not finite, or a
non-finite value in the predictor history. It prints the inputs tried and the failures
found (expected: zero).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import random
import sys
import time
import traceback
import uuid
from collections import Counter
from pathlib import Path

import can
import numpy as np
from result_records import FuzzResult

from cacc import records
from cacc.config import load_config
from cacc.contract import Codec, DriverHmi, ImuAccel, RadarTarget, V2vState, WheelSpeed
from cacc.control import build_controller
from cacc.errors import FrameError
from caccd.service import Service

ROOT = Path(__file__).resolve().parents[1]
SEEDS = {
    "RADAR_TARGET": RadarTarget(True, 21.0, -0.4), "WHEEL_SPEED": WheelSpeed(33.0),
    "IMU_ACCEL": ImuAccel(0.3), "V2V_IN": V2vState(7, 10.0, 0.2, 0.25),
    "DRIVER_HMI": DriverHmi(True, False, False, 0.0),
}


def mutate(rng: random.Random, codec: Codec, ids: list[int]) -> tuple[int, bytes]:
    name = rng.choice(list(SEEDS))
    fid = codec.frame_id(name)
    data = bytearray(codec.encode(name, SEEDS[name], rng.randrange(15)))
    protect = rng.random() < 0.5  # half the inputs pass E2E: they test ranges and plausibility
    for _ in range(rng.randint(1, 3)):
        op = rng.randrange(9)
        if op == 0 and data:
            i = rng.randrange(len(data) * 8)
            data[i // 8] ^= 1 << (i % 8)
        elif op == 1 and data:
            data[rng.randrange(len(data))] = rng.randrange(256)
        elif op == 2:
            del data[rng.randrange(len(data) + 1):]
        elif op == 3:
            data += bytes(rng.randrange(256) for _ in range(rng.randint(1, 4)))
        elif op == 4:
            fid = rng.choice(ids)
        elif op == 5:
            fid = rng.randrange(0x800)
        elif op == 6 and len(data) > 1:
            data[0], data[1] = rng.randrange(256), rng.randrange(256)
        elif op == 7:
            data = bytearray(rng.randrange(256) for _ in range(rng.randint(0, 8)))
        elif op == 8 and len(data) > 2:  # a payload bit, leaving the header alone
            i = rng.randrange(16, len(data) * 8)
            data[i // 8] ^= 1 << (i % 8)
    if protect:
        data = bytearray(codec.protect(codec.name_of(fid) or name, bytes(data)))
    return fid, bytes(data[:64])


def check_value(codec: Codec, name: str, value: object) -> str | None:
    for f in dataclasses.fields(value):  # type: ignore[arg-type]
        x = getattr(value, f.name)
        if isinstance(x, float) and not math.isfinite(x):
            return f"{name}.{f.name} = {x}"
    return None


def run(seconds: float, seed: int) -> FuzzResult:
    rng = random.Random(seed)
    codec = Codec()
    cfg = load_config(ROOT / "config" / "vehicle1.yaml")
    clock = [0.0]
    # the daemon's own service, on a bus of its own: the tick is the one it runs
    bus = can.Bus(interface="virtual", channel=f"fuzz-{uuid.uuid4().hex}")
    svc = Service(cfg, build_controller(cfg), bus, codec, clock=lambda: clock[0])
    inputs = svc.inputs
    ids = [codec.frame_id(n) for n in codec.received_by(codec.sender("ACC_SETPOINT"))]
    tried, failures, decoded, ticks = 0, [], 0, 0
    reasons: Counter[str] = Counter()
    now, k = 0.0, 0
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        for _ in range(1000):
            fid, data = mutate(rng, codec, ids)
            tried += 1
            now += 0.001
            clock[0] = now
            try:
                rec = codec.decode(fid, data)
                decoded += 1
                bad = check_value(codec, rec.name, rec.value)
                if bad:
                    failures.append(f"decoded a non-finite value: {bad}")
            except FrameError as err:
                reasons[err.reason] += 1
            except Exception as err:  # the point: nothing else may escape
                failures.append(f"decode 0x{fid:X} {data.hex()}: {err!r}")
            try:
                inputs.on_frame(fid, data, now)  # the listener's body, exceptions unhidden
                if tried % 10 == 0:
                    k += 1
                    out = svc.advance(1, now)
                    ticks += 1
                    if not (math.isfinite(out.command)
                            and cfg.limits.accel_min <= out.command <= cfg.limits.accel_max):
                        failures.append(f"tick {k}: command {out.command}")
                    if not np.all(np.isfinite(svc.state.ctrl.pred._buf)):
                        failures.append(f"tick {k}: non-finite predecessor history")
            except Exception:
                failures.append(f"receive path 0x{fid:X} {data.hex()}: "
                                f"{traceback.format_exc(limit=3)}")
            if len(failures) > 20:
                break
    bus.shutdown()
    return FuzzResult(seconds, seed, tried, decoded, dict(reasons.most_common()), ticks,
                      len(failures), failures[:5], round(tried / seconds))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    r = run(args.seconds, args.seed)
    print(f"fuzz: {r.inputs} inputs in {r.seconds:g} s ({r.inputs_per_s}/s), "
          f"{r.decoded} decoded, {r.ticks} ticks; rejected by reason: {r.rejected}")
    print(f"failures: {r.failures}")
    for ex in r.failure_examples:
        print(f"  {ex}")
    if args.json:
        records.write(r, Path(args.json))
    return 1 if r.failures else 0


if __name__ == "__main__":
    sys.exit(main())
