"""``cacc units`` writes the drop-in that brings up every CAN interface a vehicle config
binds before caccd@VEHICLE starts; with it the daemon's unit still passes
``systemd-analyze verify``."""

from __future__ import annotations

from pathlib import Path

import pytest

from cacc.cli.dropin import drop_in
from cacc.cli.main import main
from cacc.config import ChannelBinding

from .conftest import CONFIG, ROOT
from .test_systemd_units import verify


def units(config: Path, capsys: pytest.CaptureFixture[str]) -> str:
    assert main(["units", str(config)]) == 0
    return capsys.readouterr().out


def test_the_sedan_vehicle_brings_up_its_three_interfaces(capsys: pytest.CaptureFixture[str]
                                                          ) -> None:
    text = units(CONFIG / "sedan" / "vehicle1.yaml", capsys)
    assert "Requires=can-up@can0.service can-up@can1.service can-up@can2.service" in text
    assert "After=can-up@can0.service can-up@can1.service can-up@can2.service" in text
    assert ("BindsTo=sys-subsystem-net-devices-can0.device sys-subsystem-net-devices-can1"
            ".device sys-subsystem-net-devices-can2.device") in text


def test_the_default_profile_brings_up_its_one_interface(capsys: pytest.CaptureFixture[str]
                                                         ) -> None:
    text = units(CONFIG / "vehicle1.yaml", capsys)
    assert "Requires=can-up@vcan1.service\n" in text and "can-up@can1" not in text


def test_a_channel_on_another_interface_is_only_named() -> None:
    text = drop_in("v", "sedan", {"vehicle": ChannelBinding("socketcan", "can0"),
                                  "radar": ChannelBinding("pcan", "PCAN_USBBUS1")})
    assert "Requires=can-up@can0.service\n" in text
    assert "# radar: pcan PCAN_USBBUS1 is not a kernel SocketCAN interface" in text


def test_the_daemon_unit_verifies_with_the_written_drop_in(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    written = tmp_path / "written" / "bus.conf"
    written.parent.mkdir()
    written.write_text(units(CONFIG / "sedan" / "vehicle1.yaml", capsys))
    out = verify(ROOT / "systemd" / "caccd@.service", tmp_path, (written,))
    assert out.returncode == 0 and not out.stderr.strip(), out.stderr
