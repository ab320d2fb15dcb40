"""Every unit in systemd/ passes ``systemd-analyze verify`` (ExecStart pointed at this
installation's caccd, since the unit names its deployed path)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from .conftest import ROOT

UNITS = sorted((ROOT / "systemd").glob("*.service"))
DEPLOYED = "/opt/predictor-cacc/bin/caccd"


def test_there_are_units():
    assert UNITS


@pytest.mark.parametrize("unit", UNITS, ids=lambda p: p.name)
def test_unit_verifies(unit, tmp_path):
    analyze = shutil.which("systemd-analyze")
    assert analyze, "systemd-analyze missing: .ci/run installs systemd"
    caccd = Path(sys.executable).with_name("caccd")
    text = unit.read_text().replace(DEPLOYED, str(caccd))
    target = tmp_path / unit.name.replace("@.", "@vehicle1.")
    target.write_text(text)
    out = subprocess.run([analyze, "verify", str(target)], capture_output=True, text=True)
    assert out.returncode == 0 and not out.stderr.strip(), out.stderr


@pytest.mark.parametrize("unit", UNITS, ids=lambda p: p.name)
def test_unit_is_a_watched_notify_service(unit):
    text = unit.read_text()
    for line in ("Type=notify", "WatchdogSec=", "Restart=on-failure", "NoNewPrivileges=yes",
                 "ProtectSystem=strict", "User=cacc"):
        assert line in text, line
