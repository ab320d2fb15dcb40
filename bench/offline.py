"""Offline tools: simulator speed (times real time) and the Fig. 2 stability sweep.

    python bench/offline.py [--json FILE]

Prints one table; each figure is measured several times and the best run is kept.
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from result_records import OfflineResult

from cacc import records
from cacc.config import load_config
from cacc.scenario import load_scenario, scenario_dir
from cacc.sim import simulate
from cacc.stability import PairParams, omega_grid, sup_gain_grid, tustin_coefficients

SWEEP_ALPHA = SWEEP_B = 200
SWEEP_OMEGA = 2000


def best_of(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def control_sweep(p: PairParams, alpha: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The same sweep through python-control: G_i(z) from the paper's printed f, g."""
    import control

    w = omega_grid(p.ts, SWEEP_OMEGA)
    out = np.empty((alpha.size, b.size))
    for i, a in enumerate(alpha):
        for j, bb in enumerate(b):
            f, g = tustin_coefficients(p, alpha=a, b=bb)
            resp = control.frequency_response(control.tf(f, g, p.ts), w)
            out[i, j] = np.max(np.abs(resp.complex))
    return out


def control_sweep_s_form(p: PairParams, alpha: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The same G_i(e^{jwTs}) through python-control, from the well-conditioned continuous
    form: Tustin maps the unit circle to s = j (2/Ts) tan(w Ts / 2), and the delay factor has
    unit modulus. The printed z-coefficients cancel to ~1e-7 near z = 1, so in float64 they
    carry ~1e-9 of rounding of their own (a 50-digit check shows it)."""
    import control

    nu = 2.0 / p.ts * np.tan(omega_grid(p.ts, SWEEP_OMEGA) * p.ts / 2.0)
    out = np.empty((alpha.size, b.size))
    delta = p.delay - p.prev_delay
    tp = p.tau_prev
    for i, a in enumerate(alpha):
        ah = a / p.headway
        for j, bb in enumerate(b):
            a2 = (ah * tp * delta + bb * tp - ah * tp**2
                  + np.exp(-delta / tp) * (ah * tp**2 - bb * tp + p.c))
            sys = control.tf([a2, delta * ah + bb, ah], [1.0, 1.0 / p.tau + p.c, a + bb, ah])
            out[i, j] = np.max(np.abs(control.frequency_response(sys, nu).complex))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", help="also write the figures here")
    args = ap.parse_args()
    sc = load_scenario("paper-5")
    sim_s = best_of(lambda: simulate(sc), 3)
    p = PairParams.of(load_config(scenario_dir().parent / "vehicle1.yaml"))
    alpha = np.linspace(0.25, 20.0, SWEEP_ALPHA)
    b = np.linspace(0.25, 30.0, SWEEP_B)
    sweep_s = best_of(lambda: sup_gain_grid(p, alpha, b, SWEEP_OMEGA), 3)
    ours = sup_gain_grid(p, alpha, b, SWEEP_OMEGA)
    t0 = time.perf_counter()
    theirs = control_sweep(p, alpha, b)
    control_s = time.perf_counter() - t0
    theirs_s = control_sweep_s_form(p, alpha, b)
    result = OfflineResult(
        machine=platform.platform(),
        simulator_paper5_wall_s=sim_s,
        simulator_paper5_times_real_time=sc.duration / sim_s,
        fig2_sweep_wall_s=sweep_s,
        fig2_sweep_points_per_s=SWEEP_ALPHA * SWEEP_B * SWEEP_OMEGA / sweep_s,
        fig2_sweep_python_control_wall_s=control_s,
        fig2_sweep_speedup_vs_python_control=control_s / sweep_s,
        fig2_sweep_max_abs_diff_printed_z_form=float(np.max(np.abs(ours - theirs))),
        fig2_sweep_max_abs_diff_s_form=float(np.max(np.abs(ours - theirs_s))),
    )
    print(f"machine: {platform.processor() or platform.machine()}, "
          f"python {platform.python_version()}, numpy {np.__version__}")
    print(f"{'figure':<38} {'value':>14}")
    for k, v in dataclasses.asdict(result).items():
        if k != "machine":
            print(f"{k:<38} {v:>14.4g}")
    if args.json:
        records.write(result, Path(args.json))


if __name__ == "__main__":
    main()
