"""``cacc analyze [CONFIG] [--json] [--plots DIR]``: vehicle and string stability."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ..config import VehicleConfig, load_config
from ..scenario import scenario_dir
from ..stability import PairParams, assess, spectral_radius, sup_gain_grid, ts_limit

DEFAULT_CONFIG = "vehicle1.yaml"  # Figs. 2 and 3 are for vehicles 0 and 1


def add_subparser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("analyze", help="vehicle and string stability of a vehicle config")
    p.add_argument("config", nargs="?", help=f"vehicle config (default: shipped {DEFAULT_CONFIG})")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plots", metavar="DIR", help="write Figs. 2, 3 and 4 as PNG into DIR")
    p.set_defaults(func=_do_analyze)


def _do_analyze(args: argparse.Namespace) -> int:
    path = args.config or str(scenario_dir().parent / DEFAULT_CONFIG)
    cfg = load_config(path)
    report = assess(cfg)
    if args.json:
        print(json.dumps({"config": path, **report.as_dict()}, indent=2))
    else:
        verdict = {True: "pass", False: "FAIL"}
        print(f"{path}: vehicle {cfg.vehicle_id}")
        print(f"  spectral radius at Ts = {cfg.ts:g} s: {report.spectral_radius:.6f}"
              f"  (ACC fallback law: {report.fallback_spectral_radius:.6f})")
        print(f"  largest Ts keeping it below 1:   {report.ts_limit or float('nan'):.4f} s")
        print(f"  sup |G_i(e^jwTs)|:               {report.sup_gain:.9f}"
              f" at w = {report.peak_omega:.4g} rad/s")
        print(f"  vehicle stable: {verdict[report.vehicle_stable]}"
              f"   string stable: {verdict[report.string_stable]}")
    if args.plots:
        for png in write_plots(cfg, Path(args.plots)):
            print(f"wrote {png}")
    return 0 if report.stable else 1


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
