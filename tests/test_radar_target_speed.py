"""A radar that reports the target's own speed (``target_speed:``) rather than the closing
speed: the daemon takes its own speed off, a radar frame before any own speed is refused,
the bench adds it back, and a profile must say one of the two."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from cacc.config import load_config
from cacc.contract import Codec, RadarTarget, WheelSpeed
from cacc.control import PredecessorHistory
from cacc.errors import ConfigError
from cacc.profile import shipped_dir
from cacc.profile_load import parse_profile
from cacc.vehicle_codec import VehicleCodec
from caccd.inputs import Inputs

from .conftest import CONFIG

SEDAN = yaml.safe_load((shipped_dir("profiles") / "sedan.yaml").read_text())
CFG = load_config(CONFIG / "vehicle1.yaml")  # wheel radius 0.3 m


def profile(radar: dict[str, object]):  # type: ignore[no-untyped-def]
    doc = copy.deepcopy(SEDAN)
    doc["inputs"]["radar"] = radar
    return parse_profile(doc, "target.yaml", shipped_dir("profiles"))


TARGET = profile({"spacing": "RADAR_TRACK.LONG_DIST", "target_speed": "RADAR_TRACK.REL_SPEED",
                  "valid": "RADAR_TRACK.TRACK_VALID"})


def frames(vc: VehicleCodec, values: dict[str, object]) -> dict[str, tuple[str, int, bytes]]:
    out = {}
    for key, signals in vc.signals_for(values).items():
        codec = vc.codecs[key]
        out[key[1]] = (key[0], codec.frame_id, codec.encode(signals, 1))
    return out


def test_the_bench_sends_the_targets_own_speed_and_the_daemon_takes_its_own_off() -> None:
    vc = VehicleCodec(TARGET, CFG.wheel_radius)
    sent = frames(vc, {"radar": RadarTarget(True, 25.0, -1.0),
                       "speed": WheelSpeed(20.0 / CFG.wheel_radius)})
    ch, fid, data = sent["RADAR_TRACK"]
    assert vc.decode(ch, fid, data).values["inputs.radar.target_speed"] == pytest.approx(19.0)
    inputs = Inputs(CFG, Codec(), PredecessorHistory(15), TARGET, vc)
    inputs.on_frame(fid, data, 0.0, ch)  # before any own speed: no closing speed to give
    assert inputs.radar.value is None and inputs.radar.counts["no own speed"] == 1
    wch, wfid, wdata = sent["WHEEL_SPEEDS"]
    inputs.on_frame(wfid, wdata, 0.001, wch)
    inputs.on_frame(fid, data, 0.002, ch)  # the refused frame set no counter: taken now
    assert inputs.radar.value.rel_speed == pytest.approx(-1.0, abs=0.006)
    assert inputs.radar.value.spacing == pytest.approx(25.0, abs=0.006)


@pytest.mark.parametrize("radar", [
    {"spacing": "RADAR_TRACK.LONG_DIST"},
    {"spacing": "RADAR_TRACK.LONG_DIST", "rel_speed": "RADAR_TRACK.REL_SPEED",
     "target_speed": "RADAR_TRACK.REL_SPEED"},
])
def test_a_radar_says_rel_speed_or_target_speed(radar: dict[str, object], tmp_path: Path
                                                ) -> None:
    with pytest.raises(ConfigError) as err:
        profile(radar)
    assert err.value.problems == [
        "target.yaml: inputs.radar.rel_speed: (missing): give rel_speed (the target's speed "
        "less ours) or target_speed (its own), one of them"]
