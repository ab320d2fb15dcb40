"""scipy is the ``analysis`` extra: the wheel alone runs ``cacc analyze`` (the Ts limit too),
and ``cacc identify`` without scipy says, in one line, which extra brings it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from scipy.optimize import brentq

from cacc.config import load_config
from cacc.stability import spectral_radius, ts_limit

ROOT = Path(__file__).resolve().parents[1]

# a process in which scipy is not installed: every import of it fails as pip's absence would
NO_SCIPY = """
import sys
class NoScipy:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] == "scipy":
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
sys.meta_path.insert(0, NoScipy())
from cacc.cli.main import main
sys.exit(main(sys.argv[1:]))
"""


def cacc_without_scipy(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", NO_SCIPY, *argv], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


def test_analyze_gives_the_ts_limit_without_scipy():
    done = cacc_without_scipy("analyze", "config/vehicle1.yaml")
    assert done.returncode == 0, done.stderr
    assert "largest Ts keeping it below 1:   1.6650 s" in done.stdout


def test_identify_without_scipy_names_the_extra_in_one_line(tmp_path):
    log = tmp_path / "drive.log"
    log.write_text("(0.000000) vcan1 100#0000000000000000\n")
    done = cacc_without_scipy("identify", str(log), "--config", "config/vehicle1.yaml")
    assert done.returncode != 0
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "predictor-cacc[analysis]" in lines[0], done.stderr
    assert "Traceback" not in done.stderr


@pytest.mark.parametrize("tau, alpha, b, c, headway", [
    (0.067, 7.5, 12.5, 0.0, 0.6),    # vehicle 1's law (Table 2)
    (0.08, 7.5, 12.5, 0.0, 0.6),
    (0.26, 7.5, 12.5, 0.0, 0.6),
    (0.067, 16.0, 18.0, 1.0, 0.6),
    (0.5, 2.0, 3.0, 0.5, 1.2),
])
def test_the_bisection_finds_the_crossing_brentq_finds(tau, alpha, b, c, headway):
    limit = ts_limit(tau, alpha, b, c, headway)
    assert 0.0 < limit < float("inf")  # each law here crosses inside the scan
    lo, hi = limit - 0.01, limit + 0.01

    def f(t: float) -> float:
        return float(spectral_radius(tau, alpha, b, c, headway, t)) - 1.0

    # near the crossing the radius is a repeated eigenvalue's, computed to ~1e-5 (about the
    # square root of the rounding): both searches land in that band, microseconds apart
    assert limit == pytest.approx(brentq(f, lo, hi, xtol=1e-12), abs=1e-5)


def test_vehicle_1s_limit_is_the_papers():
    cfg = load_config(ROOT / "config/vehicle1.yaml")
    g = cfg.gains
    limit = ts_limit(cfg.ego.tau, g.alpha, g.b, g.c, g.headway)
    assert 1.6 < limit < 1.67  # "vehicle stability is preserved for Ts < 1.67"
