"""The integrator's tools: how long `cacc tune`, `cacc analyze --exact` and `cacc identify`
take on this machine.

    python bench/tools.py [--json FILE]

``tune`` and the exact analysis run on every shipped vehicle config; ``identify`` on a 60 s
simulated log of a known actuator (``cacc.simlog``). Each is timed the best of a few runs.
"""

from __future__ import annotations

import argparse
import platform
import tempfile
from functools import partial
from pathlib import Path

from offline import best_of  # the same best-of-n timing as the other offline figures
from result_records import ToolsResult

from cacc import records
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
    tune_s: dict[str, float] = {}
    exact_s: dict[str, float] = {}
    for path in configs:
        cfg = load_config(path)
        tune_s[path.stem] = best_of(partial(tune, cfg), 2)
        exact_s[path.stem] = best_of(partial(assess, cfg, with_ts_limit=False), 3)
    with tempfile.TemporaryDirectory() as tmp:
        log = write_actuator_log(Path(tmp) / "run.log", Actuator(0.1, 0.6))
        rec = read_record(log, None, 0.01)
        identify_s = best_of(lambda: identify(rec), 3)
    result = ToolsResult(platform.platform(), tune_s, exact_s, identify_s)
    print(f"machine: {platform.processor() or platform.machine()}, "
          f"python {platform.python_version()}")
    for what, secs in (("tune", tune_s), ("exact_analysis", exact_s)):
        for stem, v in secs.items():
            print(f"{what + '_' + stem + '_s':<34} {v:>8.3f}")
    print(f"{'identify_60s_log_s':<34} {identify_s:>8.3f}")
    if args.json:
        records.write(result, Path(args.json))

if __name__ == "__main__":
    main()
