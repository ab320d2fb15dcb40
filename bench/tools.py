"""The integrator's tools: how long `cacc tune`, `cacc analyze --exact` and `cacc identify`
take on this machine.

    python bench/tools.py [--json FILE]

``tune`` and the exact analysis run on every shipped vehicle config; ``identify`` on a 60 s
simulated log of a known actuator (``cacc.simlog``). Each is timed the best of a few runs.
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
from functools import partial
from pathlib import Path

from offline import best_of  # the same best-of-n timing as the other offline figures

from cacc.cli.identify import read_record
from cacc.config import load_config
from cacc.gate import assess
from cacc.identification import identify
from cacc.scenario import scenario_dir
from cacc.simlog import Actuator, write_actuator_log
from cacc.tuning import tune


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", help="also write the figures here")
    args = ap.parse_args()
    configs = sorted(scenario_dir().parent.glob("vehicle*.yaml"))
    rows: dict[str, float] = {}
    for path in configs:
        cfg = load_config(path)
        rows[f"tune_{path.stem}_s"] = best_of(partial(tune, cfg), 2)
        rows[f"exact_analysis_{path.stem}_s"] = best_of(
            partial(assess, cfg, with_ts_limit=False), 3)
    with tempfile.TemporaryDirectory() as tmp:
        log = write_actuator_log(Path(tmp) / "run.log", Actuator(0.1, 0.6))
        rec = read_record(log, None, 0.01)
        rows["identify_60s_log_s"] = best_of(lambda: identify(rec), 3)
    rows["tune_max_s"] = max(v for k, v in rows.items() if k.startswith("tune_vehicle"))
    rows["exact_analysis_max_s"] = max(v for k, v in rows.items()
                                       if k.startswith("exact_analysis_vehicle"))
    print(f"machine: {platform.processor() or platform.machine()}, "
          f"python {platform.python_version()}")
    for k, v in rows.items():
        print(f"{k:<34} {v:>8.3f}")
    if args.json:
        Path(args.json).write_text(json.dumps({"machine": platform.platform(), **rows},
                                              indent=2))


if __name__ == "__main__":
    main()
