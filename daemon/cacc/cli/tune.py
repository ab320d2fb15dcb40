"""``cacc tune CONFIG``: the CACC gains (alpha, b, c) with the largest robustness margin.

Searched on the exact sampled-loop test (``cacc.tuning``): among the gains that settle within
``SETTLE``, those that stay string stable for the widest band of actuator delays around the
config's D_i, with the lag 20 % off either way. Prints the recommendation beside the
config's own gains; ``--write`` puts it into the config's ``controller`` section.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

from ..config import load_config
from ..errors import ConfigError
from ..yamledit import set_values


def add_subparser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("tune", help="CACC gains with the largest robustness margin")
    p.add_argument("config", help="the vehicle's config (YAML)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="DIR", help="Fig. 2 for this vehicle, with the margins")
    p.add_argument("--write", action="store_true",
                   help="write the recommended gains into the config, then check it")
    p.set_defaults(func=_do_tune)


def _do_tune(args: argparse.Namespace) -> int:
    from ..tuning import EPS_MAX, SETTLE, TAU_SPREAD, tune

    cfg = load_config(args.config)
    r = tune(cfg)
    doc: dict[str, Any] = {
        "config": args.config, "recommended": asdict(r.best), "given": asdict(r.given),
        "candidates": r.candidates, "settle_s": SETTLE, "tau_spread": TAU_SPREAD,
        "margin_cap_s": EPS_MAX * cfg.ts, "written": None}
    if args.write:
        b = r.best
        old = set_values(Path(args.config), {"controller": {
            "alpha": f"{b.alpha:g}", "b": f"{b.b:g}", "c": f"{b.c:g}"}})
        try:
            load_config(args.config)
        except ConfigError:
            Path(args.config).write_text(old, encoding="utf-8")
            raise
        doc["written"] = args.config
    if args.plot:
        from ..extras import load_plots

        png = load_plots("cacc tune --plot").tune_figure(r, cfg, Path(args.plot))
        doc["plot"] = str(png)
    print(json.dumps(doc, indent=2) if args.json else text(doc))
    return 0 if r.best.margin_ticks >= 0 else 1


def _margin(c: dict[str, Any], cap: float) -> str:
    if c["margin_ticks"] < 0:
        return "none (not string stable with the lag 20 % off)"
    return f"+/- {c['margin']:.2f} s" + (" (the search's cap)" if c["margin"] >= cap else "")


def text(d: dict[str, Any]) -> str:
    cap = d["margin_cap_s"]
    lines = [f"{d['config']}: {d['candidates']} gain sets searched (exact test, D_c counted; "
             f"settling within {d['settle_s']:g} s; lag {d['tau_spread']:.0%} off either way)"]
    for name in ("recommended", "given"):
        c = d[name]
        lines.append(f"  {name:<11} alpha {c['alpha']:g}, b {c['b']:g}, c {c['c']:g}: "
                     f"delay margin {_margin(c, cap)}, spectral radius "
                     f"{c['spectral_radius']:.6f}, sup |G| {c['sup_gain']:.9f}")
    if d["written"]:
        lines.append(f"wrote the recommended gains into {d['written']}; config check: ok")
    if d.get("plot"):
        lines.append(f"wrote {d['plot']}")
    return "\n".join(lines)
