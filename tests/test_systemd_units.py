"""Every unit in systemd/ passes ``systemd-analyze verify`` (ExecStart pointed at this
installation's caccd, since the unit names its deployed path)."""

from __future__ import annotations

import configparser
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from .conftest import ROOT

UNITS = sorted((ROOT / "systemd").glob("*.service"))
DEPLOYED = "/opt/predictor-cacc/bin/"  # where the README's deployment installs the venv
INSTANCE = {"caccd@.service": "vehicle1", "can-up@.service": "can0",
            "cacc-can-logger@.service": "can0"}


def verify(unit: Path, tmp_path: Path,
           dropins: tuple[Path, ...] = ()) -> subprocess.CompletedProcess[str]:
    analyze = shutil.which("systemd-analyze")
    assert analyze, "systemd-analyze missing: .ci/run installs systemd"
    bindir = str(Path(sys.executable).parent) + "/"
    name = unit.name.replace("@.", f"@{INSTANCE[unit.name]}.")
    target = tmp_path / name
    target.write_text(unit.read_text().replace(DEPLOYED, bindir))
    for other in UNITS:  # what the unit refers to (can-up@can0) is found beside it
        if other != unit:
            (tmp_path / other.name).write_text(other.read_text().replace(DEPLOYED, bindir))
    if dropins:
        d = tmp_path / f"{name}.d"
        d.mkdir()
        for p in dropins:
            (d / p.name).write_text(p.read_text())
    return subprocess.run([analyze, "verify", str(target)], capture_output=True, text=True)


def test_there_are_units():
    assert UNITS


@pytest.mark.parametrize("unit", UNITS, ids=lambda p: p.name)
def test_unit_verifies(unit, tmp_path):
    out = verify(unit, tmp_path)
    assert out.returncode == 0 and not out.stderr.strip(), out.stderr


def test_daemon_unit_verifies_with_its_bus_dropin(tmp_path):
    dropins = sorted((ROOT / "systemd" / "caccd@.service.d").glob("*.conf"))
    assert dropins
    out = verify(ROOT / "systemd" / "caccd@.service", tmp_path, tuple(dropins))
    assert out.returncode == 0 and not out.stderr.strip(), out.stderr


def test_daemon_unit_is_a_watched_notify_service():
    text = (ROOT / "systemd" / "caccd@.service").read_text()
    for line in ("Type=notify", "WatchdogSec=", "Restart=on-failure", "NoNewPrivileges=yes",
                 "ProtectSystem=strict", "User=cacc", "CapabilityBoundingSet=CAP_SYS_NICE"):
        assert line in text, line


def test_logger_unit_stops_with_sigint():
    text = (ROOT / "systemd" / "cacc-can-logger@.service").read_text()
    assert "KillSignal=SIGINT" in text and "User=cacc" in text


def test_can_bringup_sets_bitrate_and_bus_off_restart():
    oneshot = (ROOT / "systemd" / "can-up@.service").read_text()
    assert "bitrate ${BITRATE} restart-ms ${RESTART_MS}" in oneshot
    net = configparser.ConfigParser()
    net.optionxform = str  # type: ignore[assignment,method-assign]
    net.read(ROOT / "systemd" / "80-can.network")
    assert net["Match"]["Name"] == "can0"
    assert net["CAN"]["BitRate"] == "500K" and net["CAN"]["RestartSec"] == "100ms"


def _service(text: str) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for line in text.splitlines():
        if "=" in line and not line.startswith("#"):
            k, v = line.split("=", 1)
            out.setdefault(k.strip(), []).append(v.strip())
    return out


def test_the_vehicle_unit_allows_no_ip_at_all():
    svc = _service((ROOT / "systemd" / "caccd@.service").read_text())
    families = " ".join(svc["RestrictAddressFamilies"]).split()
    assert sorted(families) == ["AF_CAN", "AF_NETLINK", "AF_UNIX"]
    assert svc["IPAddressDeny"] == ["any"] and "IPAddressAllow" not in svc


BENCH_DROPIN = ROOT / "systemd" / "bench" / "caccd@.service.d" / "bench-relay.conf"


def test_the_bench_dropin_adds_tcp_to_localhost_only():
    svc = _service(BENCH_DROPIN.read_text())
    assert svc["RestrictAddressFamilies"] == ["AF_INET"]
    assert svc["IPAddressAllow"] == ["localhost"] and "IPAddressDeny" not in svc


def test_daemon_unit_verifies_with_the_bench_dropin(tmp_path):
    out = verify(ROOT / "systemd" / "caccd@.service", tmp_path, (BENCH_DROPIN,))
    assert out.returncode == 0 and not out.stderr.strip(), out.stderr
