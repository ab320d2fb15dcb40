"""Offline tools: simulator speed (times real time) and the Fig. 2 stability sweep.

    python bench/offline.py [--json FILE]

Prints one table; each figure is measured several times and the best run is kept.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from collections.abc import Callable

import numpy as np

from cacc.config import load_config
from cacc.scenario import load_scenario, scenario_dir
from cacc.sim import simulate
from cacc.stability import PairParams, sup_gain_grid

SWEEP_ALPHA = SWEEP_B = 200
SWEEP_OMEGA = 2000


def best_of(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", help="also write the figures here")
    args = ap.parse_args()
    sc = load_scenario("paper-5")
    sim_s = best_of(lambda: simulate(sc), 3)
    p = PairParams.of(load_config(scenario_dir().parent / "vehicle1.yaml"))
    alpha = np.linspace(0.25, 20.0, SWEEP_ALPHA)
    b = np.linspace(0.25, 30.0, SWEEP_B)
    sweep_s = best_of(lambda: sup_gain_grid(p, alpha, b, SWEEP_OMEGA), 2)
    rows = {
        "simulator_paper5_wall_s": sim_s,
        "simulator_paper5_times_real_time": sc.duration / sim_s,
        "fig2_sweep_wall_s": sweep_s,
        "fig2_sweep_points_per_s": SWEEP_ALPHA * SWEEP_B * SWEEP_OMEGA / sweep_s,
    }
    print(f"machine: {platform.processor() or platform.machine()}, "
          f"python {platform.python_version()}, numpy {np.__version__}")
    print(f"{'figure':<38} {'value':>14}")
    for k, v in rows.items():
        print(f"{k:<38} {v:>14.4g}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"machine": platform.platform(), **rows}, fh, indent=2)


if __name__ == "__main__":
    main()
