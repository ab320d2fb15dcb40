"""The ARS408-class object list through the profile (``cacc.radar_list``): any cycle of
objects the DBC can carry is encoded and read back within the DBC's resolution, motions
through the profile's value map; the profile's problems are one line each."""

from __future__ import annotations

import copy

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from cacc.errors import ConfigError
from cacc.objects import Motion, RadarObject
from cacc.profile import shipped_dir
from cacc.profile_load import load_profile, parse_profile
from cacc.vehicle_codec import VehicleCodec

PROFILE = load_profile("sedan-objects")
CODEC = VehicleCodec(PROFILE, 0.3).objects
DOC = yaml.safe_load((shipped_dir("profiles") / "sedan-objects.yaml").read_text())

objects = st.builds(RadarObject, id=st.integers(0, 255), long_dist=st.floats(-500.0, 1138.0),
                    lat_dist=st.floats(-204.6, 204.8), rel_speed=st.floats(-128.0, 127.75),
                    lat_speed=st.floats(-64.0, 63.75), motion=st.sampled_from(list(Motion)))


@settings(max_examples=300, deadline=None)
@given(st.lists(objects, max_size=64, unique_by=lambda o: o.id), st.integers(0, 1 << 20))
def test_a_cycle_reads_back_within_the_dbcs_resolution(cycle, counter) -> None:  # type: ignore[no-untyped-def]
    assert CODEC is not None
    frames = CODEC.encode(cycle, counter)
    assert [fid for fid, _d in frames] == [0x60A] + [0x60B] * len(cycle)
    assert CODEC.header(frames[0][1]) == (counter % 65536, len(cycle))
    for o, (_fid, data) in zip(cycle, frames[1:], strict=True):
        back = CODEC.object(data)
        assert back.id == o.id
        assert back.long_dist == pytest.approx(o.long_dist, abs=0.1 + 1e-9)
        assert back.lat_dist == pytest.approx(o.lat_dist, abs=0.1 + 1e-9)
        assert back.rel_speed == pytest.approx(o.rel_speed, abs=0.125 + 1e-9)
        assert back.lat_speed == pytest.approx(o.lat_speed, abs=0.125 + 1e-9)
        assert back.motion is o.motion


def with_objects(**changes: object) -> dict:  # type: ignore[type-arg]
    doc = copy.deepcopy(DOC)
    doc["inputs"]["radar"]["objects"].update(changes)
    return doc


# (what is wrong, the profile, the start of its problem line after the source)
PROBLEMS = [
    ("an unknown signal", with_objects(id="Obj_1_General.Obj_Nr"),
     "inputs.radar.objects.id: 'Obj_1_General.Obj_Nr': Obj_1_General has no signal Obj_Nr"),
    ("the count in the object frame", with_objects(count="Obj_1_General.Obj_RCS"),
     "inputs.radar.objects: (missing): count and cycle must be signals of one header"),
    ("a motion that is no value", with_objects(motion={"signal": "Obj_1_General.Obj_DynProp",
                                                        "moving": ["sideways"]}),
     "inputs.radar.objects.motion.moving.equals: 'sideways': is neither a number nor a name"),
    ("an unknown key", with_objects(height="Obj_1_General.Obj_RCS"),
     "inputs.radar.objects.height: 'Obj_1_General.Obj_RCS': unknown key"),
]


@pytest.mark.parametrize(("what", "doc", "line"), PROBLEMS, ids=[p[0] for p in PROBLEMS])
def test_each_problem_is_one_line_naming_its_key(what, doc, line) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ConfigError) as err:
        parse_profile(doc, "p.yaml", shipped_dir("profiles"))
    assert any(s.startswith(f"p.yaml: {line}") for s in err.value.problems), err.value.problems


def test_the_in_path_window_is_checked_setting_by_setting() -> None:
    doc = copy.deepcopy(DOC)
    doc["inputs"]["radar"]["in_path"] = {"half_width": -1.0, "confirm": 2.5, "lane": 3}
    with pytest.raises(ConfigError) as err:
        parse_profile(doc, "p.yaml", shipped_dir("profiles"))
    keys = sorted(s.split(": ")[1] for s in err.value.problems)
    assert keys == ["inputs.radar.in_path.confirm", "inputs.radar.in_path.half_width",
                    "inputs.radar.in_path.lane"]
