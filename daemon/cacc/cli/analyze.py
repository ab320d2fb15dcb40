"""``cacc analyze [CONFIG] [--json] [--plots DIR]``: vehicle and string stability."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..config import VehicleConfig, load_config
from ..gate import assess
from ..scenario import scenario_dir
from ..stability import PairParams, spectral_radius, sup_gain_grid, ts_limit

DEFAULT_CONFIG = "vehicle1.yaml"  # Figs. 2 and 3 are for vehicles 0 and 1


def add_subparser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("analyze", help="vehicle and string stability of a vehicle config")
    p.add_argument("config", nargs="?", help=f"vehicle config (default: shipped {DEFAULT_CONFIG})")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plots", metavar="DIR", help="write Figs. 2, 3 and 4 as PNG into DIR")
    p.add_argument("--exact", action="store_true",
                   help="the sampled loop exactly (true hold, D_c counted) beside the paper's "
                        "Tustin test; without CONFIG, every shipped vehicle")
    p.add_argument("--tustin", action="store_true",
                   help="judge string stability by the paper's Tustin test (the default and "
                        "the daemon's gate: the exact one)")
    p.set_defaults(func=_do_analyze)


def _do_analyze(args: argparse.Namespace) -> int:
    if args.exact:
        return _do_exact(args)
    path = args.config or str(scenario_dir().parent / DEFAULT_CONFIG)
    cfg = load_config(path)
    report = assess(cfg, method="tustin" if args.tustin else "exact")
    if args.json:
        print(json.dumps({"config": path, **report.as_dict()}, indent=2))
    else:
        verdict = {True: "pass", False: "FAIL"}
        print(f"{path}: vehicle {cfg.vehicle_id}")
        print(f"  spectral radius at Ts = {cfg.ts:g} s: {report.spectral_radius:.6f}"
              f"  (ACC fallback law: {report.fallback_spectral_radius:.6f})")
        print(f"  largest Ts keeping it below 1:   {report.ts_limit or float('nan'):.4f} s")
        print(f"  sup |G_i(e^jwTs)| ({report.method}):  {report.sup_gain:.9f}"
              f" at w = {report.peak_omega:.4g} rad/s{_excess(report.sup_gain)}")
        if report.method == "exact":
            print(f"  the paper's Tustin test, no D_c:  {report.tustin_sup_gain:.9f}")
        print(f"  vehicle stable: {verdict[report.vehicle_stable]}"
              f"   string stable: {verdict[report.string_stable]}"
              f" (sup |G| <= 1 + {report.tolerance:g})")
    if args.plots:
        for png in write_plots(cfg, Path(args.plots)):
            print(f"wrote {png}")
    return 0 if report.stable else 1


def _excess(sup: float) -> str:
    return f", {sup - 1.0:.1e} above 1" if sup > 1.0 + 1e-12 else ""


def _do_exact(args: argparse.Namespace) -> int:
    """Exact against Tustin, with and without D_c, for one config or every shipped one."""
    from ..exact import Loop, closed_loop_matrix, sup_exact
    from ..gate import EXACT_STRING_TOLERANCE
    from ..stability import PairParams, sup_gain

    paths = ([args.config] if args.config
             else [str(p) for p in sorted(scenario_dir().parent.glob("vehicle*.yaml"))])
    rows: list[dict[str, Any]] = []
    for path in paths:
        cfg = load_config(path)
        loop = Loop.of(cfg)
        sup, w = sup_exact(loop)
        sup0, _ = sup_exact(Loop.of(cfg, comm=False))
        tustin, _ = sup_gain(PairParams.of(cfg))
        rho = float(np.max(np.abs(np.linalg.eigvals(closed_loop_matrix(loop)))))
        rows.append({"config": path, "vehicle": cfg.vehicle_id,
                     "comm_delay": cfg.seconds(cfg.comm_delay_ticks),
                     "spectral_radius_exact": rho,
                     "spectral_radius_magnitude": assess(cfg, with_ts_limit=False,
                                                         method="tustin").spectral_radius,
                     "sup_gain_tustin": tustin, "sup_gain_exact_no_comm": sup0,
                     "sup_gain_exact": sup, "peak_omega_exact": w,
                     "string_stable_exact": sup <= 1.0, "passes_gate":
                     sup <= 1.0 + EXACT_STRING_TOLERANCE and rho < 1.0})
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0 if all(r["passes_gate"] for r in rows) else 1
    print(f"{'vehicle':>7} {'D_c':>6} {'rho exact':>10} {'rho (Magn.)':>11} "
          f"{'sup|G| Tustin':>13} {'exact, D_c=0':>13} {'exact':>12} {'at w':>9}")
    for r in rows:
        print(f"{r['vehicle']:>7} {r['comm_delay']:>5.2f}s {r['spectral_radius_exact']:>10.6f} "
              f"{r['spectral_radius_magnitude']:>11.6f} {r['sup_gain_tustin']:>13.9f} "
              f"{r['sup_gain_exact_no_comm']:>13.9f} {r['sup_gain_exact']:>12.9f} "
              f"{r['peak_omega_exact']:>6.3f}rad/s")
    for r in rows:
        if not r["string_stable_exact"]:
            print(f"vehicle {r['vehicle']}: sup |G| = {r['sup_gain_exact']:.6f} with D_c, "
                  f"{r['sup_gain_exact'] - 1:.1e} above 1 at {r['peak_omega_exact']:.3f} "
                  f"rad/s: not string stable in the strict sense; within the gate's "
                  f"tolerance of {EXACT_STRING_TOLERANCE:g}" if r["passes_gate"] else
                  "; beyond the gate's tolerance")
    return 0 if all(r["passes_gate"] for r in rows) else 1


def write_plots(cfg: VehicleConfig, out: Path) -> list[Path]:
    from ..extras import load_plots
    from ..scenario import load_scenario
    from ..sim import simulate
    from ..stability import g_discrete_magnitude, omega_grid

    plots = load_plots("cacc analyze --plots")
    out.mkdir(parents=True, exist_ok=True)
    p = PairParams.of(cfg)
    alpha = np.linspace(0.25, 20.0, 200)
    b = np.linspace(0.25, 30.0, 200)
    sup = sup_gain_grid(p, alpha, b)
    delta = np.linspace(-0.5, 1.5, 201)
    sup_d = g_discrete_magnitude(p, omega_grid(p.ts), delta=delta).max(axis=-1)
    g = cfg.gains
    ts = np.linspace(0.001, 2.0, 800)
    rho = spectral_radius(cfg.ego.tau, g.alpha, g.b, g.c, g.headway, ts)
    limit = ts_limit(cfg.ego.tau, g.alpha, g.b, g.c, g.headway)
    sc = load_scenario("paper-5")
    return [
        plots.fig2(alpha, b, sup, (g.alpha, g.b), delta, sup_d, p.delay - p.prev_delay,
                   out / "fig2_string_stability.png"),
        plots.fig3(ts, np.asarray(rho), limit, out / "fig3_spectral_radius.png"),
        plots.fig4(simulate(sc, "predictor"), simulate(sc, "nominal"),
                   out / "fig4_paper5.png"),
    ]
