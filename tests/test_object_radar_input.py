"""An object radar as the daemon's radar input (profile ``sedan-objects``, the ARS408-class
DBC): each complete cycle's in-path target is the radar's value, spacing from the bumper and
lateral position from the centre line; each bad cycle is refused and counted by its code,
and enough of them in a row make the radar invalid, as corrupt single-target frames do."""

from __future__ import annotations

import pytest

from cacc.config import load_config
from cacc.contract import Codec, WheelSpeed
from cacc.control import PredecessorHistory
from cacc.objects import Motion, RadarObject
from cacc.profile_load import load_profile
from cacc.vehicle_codec import VehicleCodec
from caccd.inputs import Inputs

from .conftest import CONFIG

CFG = load_config(CONFIG / "sedan" / "vehicle1-objects.yaml")
PROFILE = load_profile("sedan-objects")
P = PROFILE.inputs["radar"].in_path  # type: ignore[union-attr]
LEAD = RadarObject(1, 20.0 + P.behind_bumper, -P.left_of_axis, -0.5, 0.0, Motion.MOVING)
ROADSIDE = RadarObject(9, 12.0, -5.0, -20.0, 0.0, Motion.STATIONARY)
ADJACENT = RadarObject(7, 8.0, 3.5, 1.0, 0.0, Motion.MOVING)
ONCOMING = RadarObject(11, 40.0, 0.0, -40.0, 0.0, Motion.ONCOMING)


@pytest.fixture
def rig() -> tuple[Inputs, VehicleCodec]:
    vc = VehicleCodec(PROFILE, CFG.wheel_radius)
    inputs = Inputs(CFG, Codec(), PredecessorHistory(15), PROFILE, vc)
    for key, signals in vc.signals_for({"speed": WheelSpeed(20.0 / CFG.wheel_radius)}).items():
        inputs.on_frame(vc.codecs[key].frame_id, vc.codecs[key].encode(signals, 0), 0.0,
                        key[0])
    return inputs, vc


def send(inputs: Inputs, frames: list[tuple[int, bytes]], now: float) -> None:
    for fid, data in frames:
        inputs.on_frame(fid, data, now, "radar")


def test_the_in_path_object_is_the_target_among_clutter(rig) -> None:  # type: ignore[no-untyped-def]
    inputs, vc = rig
    assert vc.objects is not None
    send(inputs, vc.objects.encode([ROADSIDE, ADJACENT, ONCOMING, LEAD], 1), 0.01)
    target = inputs.radar.value
    assert target.target_valid and target.target_id == 1
    assert target.spacing == pytest.approx(20.0, abs=0.2)  # the DBC's 0.2 m resolution
    assert target.rel_speed == pytest.approx(-0.5)
    assert inputs.radar.fresh(0.01) and inputs.radar.counts == {"frames": 1}


def test_a_cycle_with_nothing_in_the_lane_is_a_valid_frame_without_a_target(rig) -> None:  # type: ignore[no-untyped-def]
    inputs, vc = rig
    send(inputs, vc.objects.encode([ROADSIDE, ADJACENT], 1), 0.01)
    assert inputs.radar.value.target_valid is False and inputs.radar.fresh(0.01)


# (what goes wrong, the frames of cycle 2 after a good cycle 1, the count it makes, the
# cycles taken: the second only when it was complete before the stray frame)
BAD = [
    ("a missing object frame", lambda f: [*f[:-1], f[0]], "incomplete", 1),
    ("a repeated cycle counter", lambda f: f, "repeated", 1),
    ("a count beyond the frames sent", lambda f: f[:2], None, 1),
    ("an object frame beyond its count", lambda f: [*f, f[1]], "overflow", 2),
    ("one object ID twice", lambda f: [f[0], f[1], f[1]], "duplicate", 1),
]


@pytest.mark.parametrize(("what", "mangle", "code", "taken"), BAD, ids=[b[0] for b in BAD])
def test_each_bad_cycle_is_refused_and_counted(rig, what, mangle, code, taken) -> None:  # type: ignore[no-untyped-def]
    inputs, vc = rig
    good = vc.objects.encode([ADJACENT, LEAD], 1)
    send(inputs, good, 0.01)
    assert inputs.radar.counts == {"frames": 1}
    cycle = 1 if code == "repeated" else 2
    send(inputs, mangle(vc.objects.encode([ADJACENT, LEAD], cycle)), 0.06)
    if code is None:  # short of its count: incomplete once the next header comes
        assert inputs.radar.counts == {"frames": 1}
        send(inputs, vc.objects.encode([ADJACENT, LEAD], 3)[:1], 0.11)
        code = "incomplete"
    assert inputs.radar.counts.get(code) == 1, inputs.radar.counts
    assert inputs.radar.counts["frames"] == taken


def test_bad_cycles_in_a_row_make_the_radar_invalid(rig) -> None:  # type: ignore[no-untyped-def]
    inputs, vc = rig
    send(inputs, vc.objects.encode([LEAD], 1), 0.01)
    for k in range(CFG.timeouts.bad_frames):  # each cycle short of its last frame
        send(inputs, vc.objects.encode([ADJACENT, LEAD], 2 + k)[:2], 0.02 + 0.01 * k)
    send(inputs, vc.objects.encode([LEAD], 9)[:1], 0.05)  # closes the last one
    assert not inputs.radar.valid
    why = inputs.radar.problem(0.05)
    assert why is not None and "invalid" in why.text
    send(inputs, vc.objects.encode([LEAD], 10), 0.06)  # a good cycle again
    assert inputs.radar.valid


def test_a_corrupt_object_frame_is_refused_by_its_reason(rig) -> None:  # type: ignore[no-untyped-def]
    inputs, vc = rig
    frames = vc.objects.encode([LEAD], 1)
    send(inputs, [frames[0], (frames[1][0], frames[1][1][:5])], 0.01)
    assert inputs.radar.counts == {"length": 1}


@pytest.mark.parametrize(("yaw_rate", "chosen"), [(0.0, 2), (0.1, 3)])
def test_the_window_follows_the_curve_the_yaw_rate_gives(rig, yaw_rate, chosen) -> None:  # type: ignore[no-untyped-def]
    """At 20 m/s and 0.1 rad/s left the path is 4 m left of the axis 40 m ahead: the car
    there is in the lane, the one straight ahead at 30 m (2.25 m off the path) is not."""
    from cacc.contract import ImuAccel

    inputs, vc = rig
    for key, signals in vc.signals_for({"accel": ImuAccel(0.0, yaw_rate)}).items():
        inputs.on_frame(vc.codecs[key].frame_id, vc.codecs[key].encode(signals, 0), 0.005,
                        key[0])
    ahead = RadarObject(2, 30.0 + P.behind_bumper, -P.left_of_axis, 0.0, 0.0, Motion.MOVING)
    curve = RadarObject(3, 40.0 + P.behind_bumper, 4.0 - P.left_of_axis, 0.0, 0.0,
                        Motion.MOVING)
    send(inputs, vc.objects.encode([ahead, curve], 1), 0.01)
    assert inputs.radar.value.target_id == chosen
