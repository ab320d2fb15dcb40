"""``cacc simulate --scenario NAME [--controller nominal] --out DIR``: the offline platoon."""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from .. import records
from ..errors import MissingExtra
from ..extras import load_plots
from ..metrics import result_metrics
from ..scenario import load_scenario
from ..sim import LAWS, SimResult, simulate


def add_subparser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="offline simulation of a scenario")
    p.add_argument("--scenario", required=True, help="scenario name or YAML path")
    p.add_argument("--controller", choices=sorted(LAWS), default="predictor")
    p.add_argument("--unlimited", action="store_true",
                   help="no acceleration/jerk envelope: the paper's linear closed loop")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--no-plots", action="store_true")
    p.add_argument("--candump", metavar="DIR",
                   help="also write each follower's setpoints and IMU as a candump -L log "
                        "(for cacc identify)")
    p.set_defaults(func=_do_simulate)


def write_trajectories(r: SimResult, path: Path) -> None:
    n = r.v.shape[1]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        head = ["t"]
        for i in range(n):
            head += [f"x{i}", f"v{i}", f"a{i}", f"u{i}"] + ([f"s{i}"] if i else [])
        w.writerow(head)
        for k in range(r.t.size):
            row = [f"{r.t[k]:.3f}"]
            for i in range(n):
                row += [f"{r.x[k, i]:.6f}", f"{r.v[k, i]:.6f}", f"{r.a[k, i]:.6f}",
                        f"{r.u[k, i]:.6f}"] + ([f"{r.s[k, i]:.6f}"] if i else [])
            w.writerow(row)


def _do_simulate(args: argparse.Namespace) -> int:
    sc = load_scenario(args.scenario)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    r = simulate(sc, args.controller, limited=not args.unlimited)
    write_trajectories(r, out / "trajectories.csv")
    metrics = result_metrics(r)
    records.write(metrics, out / "metrics.json")
    print(f"{sc.name}: {sc.description}")
    print(f"controller {args.controller}, {sc.duration:g} s, {len(sc.followers)} followers")
    print(f"{'vehicle':>8} {'|e|_2':>8} {'peak|e|':>8} {'final ds':>9} {'min s':>8}")
    for v in metrics.vehicles:
        fs, ms = v.final_spacing_error, v.min_spacing
        print(f"{v.id:>8} {v.speed_error_l2:>8.3f} {v.speed_error_peak:>8.3f} "
              f"{'' if fs is None else f'{fs:9.3f}':>9} {'' if ms is None else f'{ms:8.2f}':>8}")
    if metrics.accel_ratios:
        print("||a_i||/||a_i-1||: " + ", ".join(
            f"{d.id}: {d.ratio:.3f}" for d in metrics.accel_ratios))
    print(f"wrote {out / 'trajectories.csv'} and {out / 'metrics.json'}")
    if args.candump:
        from ..simlog import write_result_logs

        logs = write_result_logs(r, Path(args.candump), seed=sc.noise.seed)
        print(f"wrote {', '.join(str(p) for p in logs)}")
    if not args.no_plots:
        try:
            plots = load_plots("the plot")
        except MissingExtra as err:  # the figures are written: the run succeeded
            print(f"no plot: {err}")
            return 0
        png = plots.platoon_figure(r, out / f"{sc.name}_{args.controller}.png")
        print(f"wrote {png}")
    return 0
