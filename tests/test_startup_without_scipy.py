"""The daemon (start-up gate included) and the HIL start without importing scipy.

scipy is the larger half of what they would import (over 300 modules): seconds of start-up
on a slow or emulated machine, and resident memory on a vehicle PC. It is the ``analysis``
extra, which only ``cacc identify`` and the predictor's matrix-form references need
(``tests/test_analysis_extra.py``).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

DAEMON = """
from cacc.config import load_config
from cacc.control import build_controller
from cacc.gate import assess
import caccd.app
for n in (1, 2, 3, 4):
    cfg = load_config(f"config/vehicle{n}.yaml")
    report = assess(cfg, with_ts_limit=False)
    assert report.vehicle_stable and report.string_stable, report
    build_controller(cfg)
"""

HIL = """
from cacc.scenario import load_scenario
from cacc.plant import ExactPlatoon
import cacc_hil.cli_hil, cacc_hil.hil
sc = load_scenario("paper-5")
taus = [sc.leader.tau] + [f.plant.tau for f in sc.followers]
delays = [sc.leader.delay_ticks * sc.ts] + [f.plant.delay_ticks * sc.ts for f in sc.followers]
ExactPlatoon(taus, delays, sc.plant_step)
"""

CHECK = "\nimport sys\nloaded = sorted(m for m in sys.modules if m.split('.')[0] == 'scipy')\n" \
        "assert not loaded, loaded[:5]\n"


@pytest.mark.parametrize("what, code", [("daemon", DAEMON), ("hil", HIL)])
def test_starts_without_scipy(what, code):
    done = subprocess.run([sys.executable, "-c", code + CHECK], cwd=ROOT,
                          capture_output=True, text=True)
    assert done.returncode == 0, f"{what}: {done.stderr[-2000:]}"


def test_the_check_sees_scipy_when_it_is_loaded():
    done = subprocess.run([sys.executable, "-c", "import scipy.linalg" + CHECK], cwd=ROOT,
                          capture_output=True, text=True)
    assert done.returncode != 0 and "scipy" in done.stderr
