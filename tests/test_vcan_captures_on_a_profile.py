"""The vcan stage checks a profile's captures with each channel's own DBCs: on the sedan the
powertrain's (the car's request frame, its shutdown told by its own bits), the radar's, and
our contract on the V2V gateway; the corrupted setpoint it sends is the car's request with
its checksum broken, which the drive-by-wire refuses as a checksum error."""

from __future__ import annotations

from pathlib import Path

import pytest

from cacc.contract import Codec, RadarTarget
from cacc.errors import FrameError
from cacc.modes import Mode
from cacc.scenario import load_scenario, with_profile
from cacc_hil.run import resolved_profile
from cacc_hil.suites.captures import capture_checks, channel_dbcs, setpoint_bus
from cacc_hil.suites.vcan_stage import corrupted_setpoint, split_spec
from cacc_hil.world.wiring import Wiring

from .conftest import ROOT

CODEC = Codec()
SEDAN = with_profile(load_scenario("experiment-2"), "sedan")
WIRING = Wiring.of(SEDAN.followers[0].config)
VEHICLE = WIRING.vehicle
assert VEHICLE is not None
LINES = 1100  # above captures.MIN_LINES
TARGET = RadarTarget(target_valid=True, spacing=12.5, rel_speed=-0.4)


def request(t: float, mode: Mode, engaged: bool, command: float, counter: int) -> str:
    _ch, fid, data = VEHICLE.encode_setpoint(mode, engaged, False, command, counter)
    return f"({t:.6f}) vcan1 {fid:03X}#{data.hex().upper()}"


def radar(t: float, counter: int) -> str:
    (_ch, fid, data), = [f for f in VEHICLE.encode_inputs({"radar": TARGET},
                                                          {"RADAR_TRACK": counter})]
    return f"({t:.6f}) vcan1-radar {fid:03X}#{data.hex().upper()}"


def write_captures(tmp: Path, last_engaged: bool) -> dict[str, Path]:
    vehicle = [request(100 + k / 100, Mode.CACC, True, 0.5, k) for k in range(LINES)]
    vehicle.insert(LINES // 2, f"(105.005000) vcan1 {corrupted_setpoint(CODEC, SEDAN)}")
    vehicle.append(request(120.0, Mode.CACC if last_engaged else Mode.OFF, last_engaged,
                           0.5 if last_engaged else 0.0, LINES))
    dumps = {"vcan1": tmp / "vcan1.log", "vcan1-radar": tmp / "vcan1-radar.log"}
    dumps["vcan1"].write_text("\n".join(vehicle) + "\n")
    dumps["vcan1-radar"].write_text("\n".join(radar(100 + k / 100, k) for k in range(LINES))
                                    + "\n")
    return dumps


def test_each_bus_speaks_its_channels_dbcs():
    channels = channel_dbcs(SEDAN, CODEC)
    assert {b: [p.name for p, _strict in c.files] for b, c in channels.items()} == {
        "vcan1": ["sedan_pt.dbc"], "vcan1-radar": ["sedan_radar.dbc"],
        "vcan1-v2v": ["cacc.dbc"]}
    assert channels["vcan1"].files[0][1] is False  # the powertrain DBC loads only non-strictly
    assert channels["vcan1"].setpoint_id == VEHICLE.setpoint.accel.message.frame_id
    assert channels["vcan1-radar"].setpoint_id is None
    assert setpoint_bus(SEDAN, CODEC) == "vcan1"


def test_the_default_profile_puts_the_contract_on_its_one_channel():
    channels = channel_dbcs(load_scenario("paper-5"), CODEC)
    assert list(channels) == ["vcan1", "vcan2", "vcan3", "vcan4"]
    assert all(c.setpoint_id == CODEC.frame_id("ACC_SETPOINT") for c in channels.values())


def test_the_corrupted_request_is_refused_as_a_checksum_error():
    fid, data = corrupted_setpoint(CODEC, SEDAN).split("#")
    read, _modulo = WIRING.setpoint_reader(CODEC)
    with pytest.raises(FrameError) as err:
        read(int(fid, 16), bytes.fromhex(data))
    assert err.value.reason == "crc"


@pytest.mark.parametrize(("last_engaged", "problem"), [
    (False, None),
    (True, "vcan1: last setpoint on the bus is not the shutdown frame"),
], ids=["ends disengaged", "ends engaged"])
def test_a_sedan_capture_is_checked_with_its_own_dbcs(tmp_path: Path, last_engaged: bool,
                                                       problem: str | None):
    dumps = write_captures(tmp_path, last_engaged)
    channels = channel_dbcs(SEDAN, CODEC)
    captures, problems = capture_checks(dumps, {b: channels[b] for b in dumps},
                                        corrupted_setpoint(CODEC, SEDAN), "vcan1")
    vehicle, radar_bus = captures["vcan1"], captures["vcan1-radar"]
    # the corrupted request fails its checksum but decodes: cantools does not check it
    assert (vehicle.lines, vehicle.undecoded, vehicle.frame_ids) == (LINES + 2, 0, 1)
    assert (radar_bus.lines, radar_bus.undecoded, radar_bus.last_setpoint) == (LINES, 0, None)
    assert vehicle.cantools_undecoded == 0 and vehicle.cantools_lines == 2
    assert vehicle.last_setpoint is not None and vehicle.last_setpoint.startswith("ACC_REQUEST(")
    if problem is None:
        assert problems == []
    else:
        assert len(problems) == 1 and problem in problems[0], problems


@pytest.mark.parametrize(("spec", "split"), [
    ("paper-5", ("paper-5", None)),
    ("experiment-2@sedan", ("experiment-2", "sedan")),
    ("experiment-2@config/profiles/sedan.yaml", ("experiment-2", "config/profiles/sedan.yaml")),
])
def test_a_stage_scenario_names_its_profile_after_an_at(spec: str,
                                                        split: tuple[str, str | None]):
    assert split_spec(spec) == split


def test_a_profile_given_as_a_file_is_read_from_where_it_was_named(monkeypatch):
    monkeypatch.chdir(ROOT)
    _name, given = split_spec("experiment-2@config/profiles/sedan.yaml")
    profile = resolved_profile(given)
    assert profile is not None and Path(profile).is_absolute()
    channels = channel_dbcs(with_profile(load_scenario("experiment-2"), profile), CODEC)
    assert list(channels) == ["vcan1", "vcan1-radar", "vcan1-v2v"]
