"""A radar in the fixed track slot layout as the daemon's radar input (profile
``sedan-tracks``: 16 slot messages, each with its alive counter and the car maker's
checksum): the last slot's frame closes a cycle and its in-path target is the radar's value;
an object keeps its ID while it keeps its slot, a new track in a slot is a new object; a
slot with a bad checksum or a repeated counter is refused and counted, the others go on."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cacc.config import load_config
from cacc.contract import Codec, WheelSpeed
from cacc.control import PredecessorHistory
from cacc.objects import Motion, RadarObject
from cacc.profile_load import load_profile
from cacc.radar_slots import SlotAssigner, SlotCodec, SlotRadar
from cacc.vehicle_codec import VehicleCodec
from caccd.inputs import Inputs

from .conftest import CONFIG

CFG = load_config(CONFIG / "sedan" / "vehicle1-tracks.yaml")
PROFILE = load_profile("sedan-tracks")
VC = VehicleCodec(PROFILE, CFG.wheel_radius)
SLOTS = VC.objects
assert isinstance(SLOTS, SlotCodec)
P = SLOTS.map.in_path
LEAD = RadarObject(1, 20.0 + P.behind_bumper, 0.0, -0.5, 0.0, Motion.MOVING)
POST = RadarObject(150, 12.0, -2.6, -20.0, 0.0, Motion.STATIONARY)
CAR = RadarObject(100, 6.0, 3.5, 0.5, 0.0, Motion.MOVING)


@pytest.fixture
def inputs() -> Inputs:
    inputs = Inputs(CFG, Codec(), PredecessorHistory(15), PROFILE, VC)
    for key, signals in VC.signals_for({"speed": WheelSpeed(20.0 / CFG.wheel_radius)}).items():
        inputs.on_frame(VC.codecs[key].frame_id, VC.codecs[key].encode(signals, 0), 0.0,
                        key[0])
    return inputs


def send(inputs: Inputs, frames: list[tuple[int, bytes]], now: float) -> None:
    for fid, data in frames:
        inputs.on_frame(fid, data, now, "radar")


def test_the_in_path_track_is_the_target_and_keeps_its_id(inputs: Inputs) -> None:
    slots = SlotAssigner(16)
    send(inputs, SLOTS.encode(slots.assign([POST, CAR, LEAD]), 0), 0.05)
    first = inputs.radar.value
    assert first.target_valid and first.spacing == pytest.approx(20.0, abs=0.05)
    send(inputs, SLOTS.encode(slots.assign([POST, CAR, LEAD]), 1), 0.10)
    assert inputs.radar.value.target_id == first.target_id
    assert inputs.radar.counts == {"frames": 2}


def test_a_new_track_in_the_slot_is_another_object(inputs: Inputs) -> None:
    """The old track is held while the radar may have missed it (``coast`` cycles, no
    nearer object), then the new one is the target: a target change."""
    slots = SlotAssigner(16)
    send(inputs, SLOTS.encode(slots.assign([LEAD]), 0), 0.05)
    before = inputs.radar.value.target_id
    again = [(LEAD, True)] + [(None, False)] * 15  # slot 0's new-track bit
    ids = []
    for n in range(1, P.coast + 2):
        send(inputs, SLOTS.encode(again if n == 1 else slots.assign([LEAD]), n), 0.05 * (n + 1))
        ids.append(inputs.radar.value.target_id)
    assert ids[:-1] == [before] * P.coast and ids[-1] != before


# (what is wrong with slot 3's frame, how it is spoiled, the count)
BAD = [
    ("a spoiled checksum", lambda d: bytes([d[0] ^ 0x40]) + d[1:], "crc"),
    ("a short frame", lambda d: d[:-1], "length"),
]


@pytest.mark.parametrize(("what", "spoil", "code"), BAD, ids=[b[0] for b in BAD])
def test_a_bad_slot_is_refused_and_counted_the_others_go_on(inputs, what, spoil, code) -> None:  # type: ignore[no-untyped-def]
    slots = SlotAssigner(16)
    objs = [LEAD, POST, CAR, RadarObject(151, 32.0, -2.6, -20.0, 0.0, Motion.STATIONARY)]
    for n in range(3):
        frames = SLOTS.encode(slots.assign(objs), n)
        frames[3] = (frames[3][0], spoil(frames[3][1]))
        send(inputs, frames, 0.05 * (n + 1))
    assert inputs.radar.counts == {"frames": 3, code: 3}
    assert inputs.radar.valid and inputs.radar.value.target_valid


def test_a_repeated_slot_counter_is_refused(inputs: Inputs) -> None:
    slots = SlotAssigner(16)
    send(inputs, SLOTS.encode(slots.assign([LEAD]), 0), 0.05)
    frames = SLOTS.encode(slots.assign([LEAD]), 0)  # the same counters again
    send(inputs, frames[:1], 0.10)
    assert inputs.radar.counts.get("repeated") == 1


def test_a_silent_slot_expires() -> None:
    radar = SlotRadar(SLOTS, 0.15)
    slots = SlotAssigner(16)
    for fid, data in SLOTS.encode(slots.assign([LEAD, CAR]), 0):
        radar.on_frame(fid, data, 0.0, 20.0, 0.0)
    frames = SLOTS.encode(slots.assign([LEAD, CAR]), 1)
    lead = slots.slot_of[LEAD.id]
    for fid, data in [f for k, f in enumerate(frames) if k != lead]:  # the lead's slot silent
        radar.on_frame(fid, data, 0.2, 20.0, 0.0)
    assert [o.lat_dist for o in radar.objects] == [pytest.approx(CAR.lat_dist)]


objects = st.builds(RadarObject, id=st.integers(0, 30), long_dist=st.floats(1.0, 200.0),
                    lat_dist=st.floats(-20.0, 20.0), rel_speed=st.floats(-40.0, 40.0),
                    motion=st.sampled_from([Motion.MOVING, Motion.STATIONARY,
                                            Motion.ONCOMING]))
cycles = st.lists(st.lists(objects, max_size=20, unique_by=lambda o: o.id), min_size=1,
                  max_size=15)


@settings(max_examples=200, deadline=None)
@given(cycles)
def test_every_object_in_a_slot_is_read_back_and_keeps_its_id(run) -> None:  # type: ignore[no-untyped-def]
    """Through the slots and back: each cycle the daemon's tracks are the objects in the
    radar's slots (within the DBC's resolution), and an object that keeps its slot keeps
    its track's ID."""
    radar, slots, ids = SlotRadar(SLOTS, 0.15), SlotAssigner(16, hold=0), {}
    for n, objs in enumerate(run):
        assigned = slots.assign(objs)
        for fid, data in SLOTS.encode(assigned, n):
            _target, why = radar.on_frame(fid, data, 0.05 * n, 20.0, 0.0)
            assert why is None
        tracks = {t.id % 16: t for t in radar.objects}  # a track's ID: its slot and generation
        assert len(radar.objects) == sum(o is not None for o, _new in assigned)
        for k, (o, new) in enumerate(assigned):
            if o is None:
                continue
            track = tracks[k]
            assert track.long_dist == pytest.approx(o.long_dist, abs=0.025 + 1e-9)
            assert track.motion is o.motion
            if not new:
                assert ids[o.id] == track.id
            ids[o.id] = track.id
