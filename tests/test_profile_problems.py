"""Every bad vehicle profile gives one clear line from ``cacc check-config``: an unknown
message or signal, a unit that cannot be converted, an unbound or unknown channel, an
integrity scheme that does not fit its message, a signal claimed twice, a received message
with neither a cycle time nor a timeout."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import pytest
import yaml

from cacc.cli.main import main
from cacc.profile import shipped_dir

from .conftest import CONFIG

SEDAN = yaml.safe_load((shipped_dir("profiles") / "sedan.yaml").read_text())
DROP = object()


def changed(path: str, value: Any) -> dict[str, Any]:
    doc = copy.deepcopy(SEDAN)
    *parents, last = path.split(".")
    node = doc
    for key in parents:
        node = node[key]
    if value is DROP:
        del node[last]
    else:
        node[last] = value
    return doc


def check(tmp_path: Path, doc: dict[str, Any], capsys: pytest.CaptureFixture[str],
          name: str = "car.yaml") -> tuple[int, list[str]]:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    status = main(["check-config", str(path)])
    return status, capsys.readouterr().err.strip().splitlines()


def test_the_shipped_profiles_pass(capsys: pytest.CaptureFixture[str]) -> None:
    files = sorted(str(p) for p in shipped_dir("profiles").glob("*.yaml"))
    assert main(["check-config", *files]) == 0
    out = capsys.readouterr().out
    assert "profile sedan: 6 vehicle messages, channels vehicle, radar, v2v" in out


@pytest.mark.parametrize(("key", "value", "line"), [
    ("inputs.radar.spacing", "RADAR_TRAK.LONG_DIST",
     "inputs.radar.spacing: 'RADAR_TRAK.LONG_DIST': unknown message RADAR_TRAK"),
    ("inputs.radar.spacing", "RADAR_TRACK.DIST",
     "inputs.radar.spacing: 'RADAR_TRACK.DIST': RADAR_TRACK has no signal DIST"),
    ("inputs.speed.unit", "furlong/fortnight",
     "inputs.speed.unit: 'furlong/fortnight': unit 'furlong/fortnight' does not convert to "
     "m/s"),
    ("inputs.accel.signal", "ESP_STATUS.YAW_RATE",
     "inputs.accel: 'ESP_STATUS.YAW_RATE': unit 'deg/s' does not convert to m/s^2"),
    ("inputs.v2v.channel", "gateway",
     "inputs.v2v.channel: 'gateway': must name a channel of channels: (vehicle, radar, v2v)"),
    ("messages.RADAR_TRACK.integrity", "e2e-p5",
     "messages.RADAR_TRACK.integrity: 'e2e-p5': RADAR_TRACK has no checksum signal"),
    ("messages.ACC_BUTTONS.integrity", "sedan-sum8",
     "messages.ACC_BUTTONS.integrity: 'sedan-sum8': ACC_BUTTONS has no checksum signal"),
    ("messages.ESP_STATUS.integrity", "e2e-p1",
     "messages.ESP_STATUS.integrity: 'e2e-p1': ESP_STATUS e2e-p1 needs its CRC at 56|8"),
    ("inputs.driver.brake", "PEDALS.GAS_PEDAL",
     "inputs.driver.gas: 'PEDALS.GAS_PEDAL': is claimed twice (also by inputs.driver.brake)"),
    ("inputs.driver.cancel.equals", "RES_ACCEL",
     "inputs.driver.cancel: 'ACC_BUTTONS.CRUISE_BUTTONS': is claimed twice (also by "
     "inputs.driver.engage)"),
    ("inputs.driver.brake", "ESP_STATUS.COUNTER",
     "inputs.driver.brake: 'ESP_STATUS.COUNTER': is the sedan-sum8 scheme's own signal"),
    ("messages.WHEEL_SPEEDS", {"integrity": "none"},
     "messages.WHEEL_SPEEDS.timeout: (missing): WHEEL_SPEEDS has no GenMsgCycleTime in its "
     "DBC: give its timeout in s"),
    ("channels.vehicle.strict", True,
     "channels.vehicle.dbc[0]: "),
    ("inputs.driver.engage.equals", "PRESSED",
     "inputs.driver.engage.equals: 'PRESSED': is neither a number nor a name of "
     "CRUISE_BUTTONS's value table"),
    ("outputs.setpoint.set.ACC_ENABLED", "always",
     "outputs.setpoint.set.ACC_ENABLED: 'always': must be a number or one of engaged, "
     "takeover, braking, mode"),
])
def test_a_bad_profile_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                   key: str, value: Any, line: str) -> None:
    status, err = check(tmp_path, changed(key, value), capsys)
    assert status == 2
    assert len(err) == 1, err
    assert err[0].startswith(f"cacc: error: {tmp_path / 'car.yaml'}: {line}"), err[0]


def test_a_strict_load_says_to_load_non_strictly(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    _status, err = check(tmp_path, changed("channels.vehicle.strict", True), capsys)
    assert "overlapping" in err[0] and "say strict: false on the channel" in err[0]


def config_with(tmp_path: Path, **top: Any) -> dict[str, Any]:
    doc = yaml.safe_load((CONFIG / "vehicle1.yaml").read_text())
    doc.update(top)
    return doc


@pytest.mark.parametrize(("channels", "line"), [
    ({"vehicle": {"channel": "can0"}, "radar": {"channel": "can1"}},
     "channels.v2v: (missing): profile sedan's channel v2v is not bound to an interface"),
    ({"vehicle": {"channel": "can0"}, "radar": {"channel": "can1"}, "v2v": {"channel": "can2"},
      "chassis": {"channel": "can3"}},
     "channels.chassis: 'can3': profile sedan has no channel chassis"),
    ({"vehicle": {"channel": "can0", "bitrate": 500000}, "radar": {"channel": "can1"},
      "v2v": {"channel": "can2"}},
     "channels.vehicle.bitrate: 500000: unknown key (known: interface, channel, options)"),
])
def test_a_config_binds_every_channel_of_its_profile(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], channels: dict[str, Any],
        line: str) -> None:
    status, err = check(tmp_path, config_with(tmp_path, profile="sedan", channels=channels),
                        capsys, "vehicle.yaml")
    assert status == 2
    assert len(err) == 1, err
    assert err[0].startswith(f"cacc: error: {tmp_path / 'vehicle.yaml'}: {line}"), err[0]


def test_a_config_on_the_sedan_checks(tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    channels = {"vehicle": {"channel": "can0"}, "radar": {"channel": "can1"},
                "v2v": {"channel": "can2", "options": {"receive_own_messages": False}}}
    path = tmp_path / "vehicle.yaml"
    path.write_text(yaml.safe_dump(config_with(tmp_path, profile="sedan", channels=channels)))
    assert main(["check-config", str(path)]) == 0
    assert "profile sedan, vehicle on can0, radar on can1, v2v on can2" in \
        capsys.readouterr().out


@pytest.mark.parametrize(("key", "value"), [
    ("inputs.radar.spacing", "RADAR_TRAK.LONG_DIST"),
    ("messages.ESP_STATUS.integrity", "e2e-p1"),
    ("messages.WHEEL_SPEEDS", {"integrity": "none"}),
])
def test_caccd_refuses_a_bad_profile_with_the_same_lines(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], key: str, value: Any) -> None:
    from caccd.app import main as caccd

    profile = tmp_path / "car.yaml"
    profile.write_text(yaml.safe_dump(changed(key, value), sort_keys=False))
    channels = {n: {"channel": f"vcan{k}"} for k, n in enumerate(("vehicle", "radar", "v2v"))}
    config = tmp_path / "vehicle.yaml"
    config.write_text(yaml.safe_dump(config_with(tmp_path, profile="car.yaml",
                                                 channels=channels)))
    assert main(["check-config", str(config)]) == 2
    checked = [ln.removeprefix("cacc: error: ") for ln in capsys.readouterr().err.splitlines()]
    assert caccd(["--config", str(config)]) == 2
    refused = [ln.removeprefix("caccd: error: ")
               for ln in capsys.readouterr().err.splitlines()]
    assert refused == checked and len(refused) == 1 and "Traceback" not in refused[0]


@pytest.mark.parametrize("command", ["replay", "identify"])
def test_replay_and_identify_want_one_log_per_channel_of_the_profile(
        capsys: pytest.CaptureFixture[str], command: str) -> None:
    log = Path(__file__).parent / "data" / "experiment-2-vcan1.log.gz"
    assert main([command, str(log), "--config", str(CONFIG / "sedan" / "vehicle1.yaml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"cacc: error: {CONFIG / 'sedan' / 'vehicle1.yaml'}: profile sedan has 3 "
                   "channel(s) (vehicle, radar, v2v): give one log each, in that order (got 1)"]


def test_used_signals_that_overlap_in_a_non_strict_dbc_are_one_line(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # GATEWAY_INFO's RESERVED_1 overlaps SW_VERSION: why the DBC loads only non-strictly
    doc = changed("inputs.driver.gas", {"signal": "GATEWAY_INFO.RESERVED_1", "above": 0})
    doc["inputs"]["driver"]["brake"] = "GATEWAY_INFO.SW_VERSION"
    doc["messages"]["GATEWAY_INFO"] = doc["messages"].pop("PEDALS")  # PEDALS: unused now
    status, err = check(tmp_path, doc, capsys)
    assert status == 2
    assert err == [f"cacc: error: {tmp_path / 'car.yaml'}: messages.GATEWAY_INFO: "
                   "'GATEWAY_INFO': the signals SW_VERSION and RESERVED_1 overlap in the DBC"]
