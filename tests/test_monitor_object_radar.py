"""The monitor over a car with an object radar (``sedan-objects``): the radar's frames are
assembled into cycles as the daemon assembles them, the row's spacing is the in-path
target's, not a clutter object's, and a bad cycle is counted against its message."""

from __future__ import annotations

import dataclasses

import pytest

from cacc.config import load_config
from cacc.objects import Motion, RadarObject
from cacc.platoon_view import PlatoonView, profile_of
from cacc.vehicle_codec import VehicleCodec

from .conftest import CONFIG

CFG = dataclasses.replace(load_config(CONFIG / "sedan" / "vehicle1-objects.yaml"), channels={})
VC = VehicleCodec(profile_of(CFG), CFG.wheel_radius)
LEAD = RadarObject(1, 24.9, -0.2, -1.0, 0.0, Motion.MOVING)  # 24.5 m from the bumper
CLUTTER = [RadarObject(150, 8.0, -2.8, -20.0, 0.0, Motion.STATIONARY),
           RadarObject(100, 4.0, 3.3, 0.5, 0.0, Motion.MOVING)]


def cycle(view: PlatoonView, t: float, n: int, objects: list[RadarObject]) -> None:
    assert VC.objects is not None
    for fid, data in VC.objects.encode(objects, n):
        view.on_frame("vcan1-radar", t, fid, data)


def test_the_row_shows_the_in_path_target_among_clutter() -> None:
    view = PlatoonView(["vcan1"], configs=[CFG])
    for n in range(3):
        cycle(view, n * 0.05, n, [*CLUTTER, LEAD])
    v = view.vehicles["vcan1"]
    assert v.radar is not None and v.radar.target_id == 1
    assert v.radar.spacing == pytest.approx(24.5, abs=0.2)
    assert v.counts["Obj_1_General"].frames == 9 and not v.counts["Obj_1_General"].bad
    assert v.spacing and v.spacing[-1][1] == pytest.approx(24.5, abs=0.2)  # the window


def test_a_bad_cycle_is_counted_against_its_message() -> None:
    view = PlatoonView(["vcan1"], configs=[CFG])
    cycle(view, 0.0, 0, [LEAD])
    cycle(view, 0.05, 0, [LEAD])  # the same cycle counter again
    assert view.vehicles["vcan1"].counts["Obj_0_Status"].bad == {"repeated": 1}


def test_a_track_slot_radar_is_read_as_the_daemon_reads_it() -> None:
    from cacc.radar_slots import SlotAssigner

    cfg = dataclasses.replace(load_config(CONFIG / "sedan" / "vehicle1-tracks.yaml"),
                              channels={})
    vc = VehicleCodec(profile_of(cfg), cfg.wheel_radius)
    assert vc.objects is not None
    view, slots = PlatoonView(["vcan1"], configs=[cfg]), SlotAssigner(16)
    lead = dataclasses.replace(LEAD, long_dist=25.1, lat_dist=0.0)  # the sensor 0.6 m back
    for n in range(3):
        frames = vc.objects.encode(slots.assign([*CLUTTER, lead]), n)  # type: ignore[call-arg]
        frames[1] = (frames[1][0], bytes([frames[1][1][0] ^ 1]) + frames[1][1][1:])  # the post
        for fid, data in frames:
            view.on_frame("vcan1-radar", n * 0.05, fid, data)
    v = view.vehicles["vcan1"]
    assert v.radar is not None and v.radar.spacing == pytest.approx(24.5, abs=0.05)
    assert v.counts["RADAR_TRACK_01"].bad == {"crc": 3}  # its checksum, as the daemon's
