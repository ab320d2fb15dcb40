"""The monitor through a vehicle profile (the sedan): a vehicle is all of its profile's
channels, the car's own frames are checked by their counters and car-maker checksums and
decoded through the profile, our contract's frames where the profile puts them; the
vehicle's buses as its config binds them or as the bench names them."""

from __future__ import annotations

import dataclasses

import pytest

from cacc.cli.monitor import vehicle_channels
from cacc.config import load_config
from cacc.contract import CaccStatus, Codec, DriverHmi, ImuAccel, RadarTarget, WheelSpeed
from cacc.modes import Mode
from cacc.monitor_text import detail_lines, vehicle_row
from cacc.platoon_view import PlatoonView, bus_names, profile_of
from cacc.vehicle_codec import VehicleCodec

from .conftest import CONFIG

SEDAN = load_config(CONFIG / "sedan" / "vehicle1.yaml")
BENCH = dataclasses.replace(SEDAN, channels={})  # as the bench runs it: its own bus names
CODEC = Codec()
VC = VehicleCodec(profile_of(SEDAN), SEDAN.wheel_radius)
BUS = {"vehicle": "vcan1", "radar": "vcan1-radar", "v2v": "vcan1-v2v"}
STATUS = CaccStatus(mode=int(Mode.CACC), takeover_request=False, fault_radar=False,
                    fault_wheel_speed=False, fault_imu=False, fault_v2v_stale=False,
                    fault_v2v_implausible=False, fault_hmi=False, fault_deadline=False,
                    fault_send=False, fault_internal=False, wake_lateness_p99=0.5,
                    compute_p99=0.2, overrun_count=0, rx_count=0)


def car_frames(view: PlatoonView, t: float, n: int, radar: RadarTarget) -> None:
    """One cycle of the car's own sensor frames, and its setpoint, as the bench sends them."""
    values = {"radar": radar, "speed": WheelSpeed(20.0 / SEDAN.wheel_radius),
              "accel": ImuAccel(-0.25), "driver": DriverHmi(False, False, False, 0.0)}
    for channel, fid, data in VC.encode_inputs(values, dict.fromkeys(
            ("RADAR_TRACK", "WHEEL_SPEEDS", "ESP_STATUS", "ACC_BUTTONS", "PEDALS"), n)):
        view.on_frame(BUS[channel], t, fid, data)
    channel, fid, data = VC.encode_setpoint(Mode.CACC, True, False, -0.75, n)
    view.on_frame(BUS[channel], t, fid, data)


@pytest.mark.parametrize(("cfg", "primary", "buses"), [
    (BENCH, "vcan1", {"vcan1": "vehicle", "vcan1-radar": "radar", "vcan1-v2v": "v2v"}),
    (SEDAN, "can0", {"can0": "vehicle", "can1": "radar", "can2": "v2v"}),  # as it binds them
    (SEDAN, "vcan3", {"vcan3": "vehicle", "vcan3-radar": "radar", "vcan3-v2v": "v2v"}),
])
def test_a_vehicles_buses_as_bound_or_as_the_bench_names_them(cfg, primary, buses):
    assert bus_names(cfg, primary) == buses


def test_a_recordings_buses_group_into_vehicles_by_their_profile():
    seen = ["vcan1", "vcan1-radar", "vcan1-v2v", "vcan2", "vcan2-radar", "vcan2-v2v"]
    assert vehicle_channels(seen, [BENCH, BENCH]) == ["vcan1", "vcan2"]
    assert vehicle_channels(seen, []) == seen  # no configs: a bus is a vehicle


def test_the_cars_own_frames_through_the_profile():
    view = PlatoonView(["vcan1"], configs=[BENCH])
    assert set(view.buses) == set(BUS.values())
    for n in range(5):
        car_frames(view, n * 0.01, n, RadarTarget(True, 24.5, -1.25, 7))
        view.on_frame("vcan1-v2v", n * 0.01, CODEC.frame_id("CACC_STATUS"),
                      CODEC.encode("CACC_STATUS", STATUS, n))
    v = view.vehicles["vcan1"]
    assert v.mode is Mode.CACC and view.unknown == 0
    assert v.radar == RadarTarget(True, pytest.approx(24.5), pytest.approx(-1.25), 7)
    assert v.setpoint is not None and v.setpoint.accel_cmd == pytest.approx(-0.75, abs=1e-3)
    assert v.setpoint.engaged and not v.setpoint.takeover_request
    assert {"RADAR_TRACK", "WHEEL_SPEEDS", "ESP_STATUS", "ACC_REQUEST", "CACC_STATUS"} \
        <= set(v.counts)
    assert all(c.frames == 5 and not c.bad and not c.lost for c in v.counts.values())
    assert len(v.spacing) == 1 and v.spacing[0][1] == pytest.approx(24.5)  # sampled window
    lines = "\n".join(detail_lines(v))
    assert "input RADAR_TRACK: LONG_DIST=24.5" in lines and "TRACK_ID=7" in lines
    assert "output ACC_REQUEST: ACCEL_CMD=-0.75" in lines
    row = vehicle_row(v, view.now)
    assert row[4] == "24.50" and row[9] == "-0.75"


def test_a_car_makers_checksum_failure_is_counted_not_taken():
    view = PlatoonView(["vcan1"], configs=[BENCH])
    car_frames(view, 0.0, 0, RadarTarget(True, 24.5, -1.25, 7))
    fid = VC.codecs[("vehicle", "ESP_STATUS")].frame_id
    values = {"accel": ImuAccel(-3.0)}
    (_channel, _fid, data), = VC.encode_inputs(values, {"ESP_STATUS": 1})
    corrupt = bytes(data[:-1]) + bytes([data[-1] ^ 0xFF])
    view.on_frame("vcan1", 0.01, fid, corrupt)
    counts = view.vehicles["vcan1"].counts["ESP_STATUS"]
    assert counts.frames == 2 and sum(counts.bad.values()) == 1
    lines = "\n".join(detail_lines(view.vehicles["vcan1"]))
    assert "LONG_ACCEL=-0.25" in lines  # the good frame's, not the corrupted one's


def test_the_default_profile_is_one_contract_channel_as_before():
    view = PlatoonView(["vcan1"], configs=[load_config(CONFIG / "vehicle1.yaml")])
    assert view.buses == ["vcan1"] and view.vehicles["vcan1"].vehicle is None
