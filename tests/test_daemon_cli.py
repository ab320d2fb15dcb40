"""caccd's start-up: clear one-line errors, the stability gate, bus errors."""

from __future__ import annotations

import pytest

from caccd.app import main

from .conftest import CONFIG


def test_bad_config_is_one_line_and_exit_2(tmp_path, capsys):
    p = tmp_path / "v.yaml"
    p.write_text((CONFIG / "vehicle1.yaml").read_text().replace("tau: 0.067 ", "tau: -1 ", 1))
    assert main(["--config", str(p)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"caccd: error: {p}: vehicle.tau: -1: must be > 0"]


def unstable(tmp_path):
    p = tmp_path / "v.yaml"
    p.write_text((CONFIG / "vehicle1.yaml").read_text().replace("b: 12.5", "b: 11.0"))
    return p


def test_unstable_config_is_refused(tmp_path, capsys):
    assert main(["--config", str(unstable(tmp_path)), "--interface", "virtual"]) == 1
    err = capsys.readouterr().err
    assert "not string-stable" in err and "--allow-unstable" in err and "Traceback" not in err


def test_allow_unstable_logs_a_loud_warning(tmp_path, capsys, monkeypatch):
    import caccd.app as app

    monkeypatch.setattr(app.Service, "run", lambda self, max_ticks=None: _noop())
    assert main(["--config", str(unstable(tmp_path)), "--interface", "virtual",
                 "--channel", "x", "--allow-unstable"]) == 0
    assert "level=CRITICAL event=UNSTABLE_CONFIG_ALLOWED" in capsys.readouterr().out


async def _noop() -> None:
    return None


@pytest.mark.parametrize("interface,channel,needle", [
    ("socketcan", "vcan9", ("no such device", "ip link add dev vcan9 type vcan", "no SocketCAN")),
    ("remote", "ws://127.0.0.1:1/", ("cannot open remote channel",)),
])
def test_bus_that_cannot_open_is_one_clear_line(capsys, interface, channel, needle):
    assert main(["--config", str(CONFIG / "vehicle1.yaml"), "--interface", interface,
                 "--channel", channel]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("caccd: error: cannot open")
    assert any(n in err[0] for n in needle), err


def test_python_can_configuration_conventions_still_work(tmp_path, monkeypatch):
    """With bus.interface/channel left empty, python-can's own config (here the environment)
    names the bus."""
    import caccd.app as app
    from cacc.config import load_config
    from cacc.profile_load import vehicle_profile

    text = (CONFIG / "vehicle1.yaml").read_text()
    text = text.replace("interface: socketcan", "interface: null").replace(
        "channel: vcan1", "channel: null")
    p = tmp_path / "v.yaml"
    p.write_text(text)
    monkeypatch.setenv("CAN_INTERFACE", "virtual")
    monkeypatch.setenv("CAN_CHANNEL", "from-env")
    _profile, bindings = vehicle_profile(load_config(p))
    bus = app.open_bus(bindings["vehicle"], [(0x110, False)])
    try:
        assert "from-env" in str(bus.channel_info)
    finally:
        bus.shutdown()
