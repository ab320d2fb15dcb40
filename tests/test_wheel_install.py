"""The built wheel carries everything a vehicle PC needs: installed into an empty venv, with
no checkout anywhere on its path, it analyses the shipped config, simulates paper-5, checks
a config with ``caccd --check`` and installs the units, the sysusers file and the configs
with ``cacc deploy``. scipy is not among what it brings (the ``analysis`` extra): ``cacc
identify`` says so in one line.

The wheel is built from this checkout (``python -m build``, as ``make dist`` does) and its
dependencies come from the package index, as on a vehicle PC.
"""

from __future__ import annotations

import os
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest

from .conftest import ROOT

pytestmark = [pytest.mark.processes, pytest.mark.slow]

INSTALL_TIMEOUT = 600.0  # s: the dependencies from the index, numpy among them


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(the empty venv's bin folder, a work folder outside the checkout)."""
    tmp = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "build", "--wheel", "--outdir", str(tmp / "dist"),
                    str(ROOT)], check=True, capture_output=True, timeout=INSTALL_TIMEOUT)
    (wheel,) = (tmp / "dist").glob("predictor_cacc-*.whl")
    venv.create(tmp / "venv", with_pip=True)  # no system site-packages, nothing installed
    bin_dir = tmp / "venv" / "bin"
    done = subprocess.run([str(bin_dir / "pip"), "install", "--quiet", str(wheel)],
                          capture_output=True, text=True, timeout=INSTALL_TIMEOUT)
    assert done.returncode == 0, done.stderr[-2000:]
    work = tmp / "work"
    work.mkdir()
    return bin_dir, work


def run(installed: tuple[Path, Path], *cmd: str) -> subprocess.CompletedProcess[str]:
    bin_dir, work = installed
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{bin_dir}:/usr/bin:/bin"
    return subprocess.run([str(bin_dir / cmd[0]), *cmd[1:]], cwd=work, env=env,
                          capture_output=True, text=True, timeout=300)


def test_the_wheel_holds_the_dbcs_configs_scenarios_and_units(installed):
    (wheel,) = installed[0].parent.parent.glob("dist/*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for needed in ("cacc/data/cacc.dbc", "cacc/data/dbc/sedan/sedan_pt.dbc",
                   "cacc/data/config/vehicle1.yaml", "cacc/data/config/profiles/sedan.yaml",
                   "cacc/data/config/scenarios/paper-5.yaml",
                   "cacc/data/config/scenarios/faults/radar-dropout.yaml",
                   "cacc/data/systemd/caccd@.service", "cacc/data/systemd/cacc.sysusers.conf"):
        assert needed in names, needed


def test_it_runs_from_the_installed_package_alone(installed):
    where = run(installed, "python", "-c", "import cacc, caccd; print(cacc.__file__)")
    assert where.returncode == 0 and str(installed[0].parent) in where.stdout, where
    assert str(ROOT) not in where.stdout


def test_cacc_analyze(installed):
    done = run(installed, "cacc", "analyze")
    assert done.returncode == 0, done.stderr
    assert "string" in done.stdout.lower()


def test_cacc_simulate_paper_5(installed):
    done = run(installed, "cacc", "simulate", "--scenario", "paper-5", "--out", "sim",
               "--no-plots")
    assert done.returncode == 0, done.stderr
    assert (installed[1] / "sim" / "metrics.json").exists()


def test_caccd_checks_the_shipped_config(installed):
    root = installed[1] / "root"
    assert run(installed, "cacc", "deploy", "--root", str(root)).returncode == 0
    done = run(installed, "caccd", "--config", str(root / "etc/cacc/vehicle1.yaml"), "--check")
    assert done.returncode == 0, done.stderr
    assert "ok (profile default" in done.stdout
    for unit in ("caccd@.service", "can-up@.service", "cacc-can-logger@.service"):
        assert (root / "etc/systemd/system" / unit).read_text() == \
            (ROOT / "systemd" / unit).read_text()


def test_the_wheel_alone_brings_no_scipy_and_identify_names_its_extra(installed):
    assert run(installed, "python", "-c", "import scipy").returncode != 0
    (installed[1] / "drive.log").write_text("(0.000000) vcan1 100#0000000000000000\n")
    done = run(installed, "cacc", "identify", "drive.log", "--config", "vehicle1.yaml")
    assert done.returncode != 0
    assert done.stderr.strip().splitlines() == [
        "cacc: error: cacc identify needs scipy, which is not installed: "
        "pip install 'predictor-cacc[analysis]'"], done.stderr
