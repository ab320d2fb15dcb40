"""The controller step and the daemon's whole tick, in-process.

    python bench/control_step.py [--json FILE]

1. predictor law with the precomputed gains vs the naive form of eq. (8) (matrix exponentials
   and sums recomputed each tick), same inputs;
2. the gain dot products alone;
3. the daemon's whole tick (latest inputs -> mode logic -> control -> clamp -> encode ->
   send), engaged in CACC: p50 / p99 / max, both back to back and paced at 100 Hz (where
   the CPU idles between ticks, as on the vehicle). It sends on python-can's virtual bus,
   whose ``send`` deep-copies every message into the other bus's queue (about 20 us a frame
   here, three frames a tick, back to back), and again on a channel of the bench's relay,
   started for it, where a send packs a record and writes it to a socket, as the daemon's
   sends do in ``cacc bench``: whether the test double over- or understates the daemon's
   own bus.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from result_records import Spread, StepResult

from cacc import records
from cacc.config import load_config
from cacc.control import build_controller, law_params
from cacc.predictor import naive_command, predictor_gains
from cacc.scenario import scenario_dir
from caccd.rt import try_hold_dma_latency

VEHICLE = "vehicle2.yaml"  # the longest delays of Table 2: 60 ego and 30 predecessor terms
# (case, paced at 100 Hz, cpu_dma_latency held at 0, bus the tick sends on)
TICK_CASES = (("back_to_back", False, False, "virtual"),
              ("100hz", True, False, "virtual"),
              ("100hz_dma0", True, True, "virtual"),
              ("relay_back_to_back", False, False, "relay"),
              ("relay_100hz", True, False, "relay"))


def per_call(fn: Callable[[], object], n: int) -> float:
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def tick_times(paced: bool, n: int, bus_kind: str = "virtual") -> np.ndarray:
    from tick import _daemon_tick  # the same daemon set-up as the wake-up benchmark

    with _daemon_tick(bus_kind) as (step, svc):
        for k in range(50):
            step(k)
        out = np.empty(n)
        next_t = time.monotonic()
        for i in range(n):
            if paced:
                next_t += 0.01
                time.sleep(max(0.0, next_t - time.monotonic()))
            svc.drain_inputs(50 + i)
            t0 = time.perf_counter()
            svc.tick_only(50 + i)
            out[i] = time.perf_counter() - t0
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json")
    ap.add_argument("--ticks", type=int, default=3000)
    args = ap.parse_args()
    cfg = load_config(scenario_dir().parent / VEHICLE)
    p = law_params(cfg)
    g = predictor_gains(p)
    rng = np.random.default_rng(0)
    xbar = rng.normal(size=5)
    ego = rng.normal(size=p.delay_ticks)
    pred = rng.normal(size=p.prev_delay_ticks)
    naive = per_call(lambda: naive_command(p, xbar, ego, pred), 20)
    fast = per_call(lambda: float(g.K @ xbar + g.g @ ego + g.h @ pred), 20000)
    ctrl = build_controller(cfg)
    from cacc.control import StepInputs, control_step, initial_state

    st = initial_state(ctrl)
    x = StepInputs(21.0, 10.0, 10.0, 0.0, 0.0, 100)
    step = per_call(lambda: control_step(ctrl, st, x), 20000)
    ticks: dict[str, Spread] = {}
    for key, paced, dma, bus_kind in TICK_CASES:
        # /dev/cpu_dma_latency = 0, as caccd's realtime.cpu_dma_latency: 0 does
        held = try_hold_dma_latency(0) if dma else None
        if dma and held is None:
            continue  # not permitted here: the 100 Hz row stands alone
        t = tick_times(paced, args.ticks, bus_kind) * 1e6
        if held is not None:
            os.close(held)
        ticks[key] = Spread(float(np.percentile(t, 50)), float(np.percentile(t, 99)),
                            float(t.max()))
    result = StepResult(platform.platform(), naive * 1e6, fast * 1e6, step * 1e6,
                        naive / fast, ticks)
    print(f"machine: {platform.machine()}, python {platform.python_version()}, "
          f"numpy {np.__version__}; {VEHICLE}: {p.delay_ticks} ego + {p.prev_delay_ticks} "
          "predecessor terms")
    for k in ("naive_eq8_us", "precomputed_dot_us", "control_step_us",
              "speedup_naive_over_precomputed"):
        print(f"{k:<36} {getattr(result, k):>12.2f}")
    for k, sp in ticks.items():
        print(f"{k + ' p50 / p99 / max us':<36} {sp.p50:>8.1f} {sp.p99:>8.1f} {sp.max:>8.1f}")
    if args.json:
        records.write(result, Path(args.json))

if __name__ == "__main__":
    main()
