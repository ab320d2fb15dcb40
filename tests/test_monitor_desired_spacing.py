"""Given each vehicle's config, the monitor shows the spacing its daemon aims at, r_i + h_i v_i
(the ACC fallback's headway in ACC_FALLBACK), and traces the spacing error; without one it
shows neither; the command takes one config per vehicle or says so in one line."""

from __future__ import annotations

import dataclasses

import pytest

from cacc.config import load_config
from cacc.modes import Mode
from cacc.monitor_text import COLUMNS, sparkline, vehicle_row
from cacc.platoon_view import PlatoonView
from cacc.recording import merged

from .conftest import ROOT

LOG = ROOT / "tests" / "data" / "experiment-2-vcan1.log.gz"
CONFIG = ROOT / "config" / "vehicle1.yaml"  # experiment-2's follower


def replayed(configs: list | None) -> PlatoonView:
    view = PlatoonView(["vcan1"], configs=configs)
    for f in merged([LOG]):
        view.on_frame(*f)
    return view


def test_the_desired_spacing_and_its_error_from_the_config():
    cfg = load_config(CONFIG)
    v = replayed([cfg]).vehicles["vcan1"]
    assert v.mode is Mode.CACC and v.own is not None and v.radar is not None
    want = cfg.gains.standstill + cfg.gains.headway * v.own.speed
    assert v.desired_spacing() == pytest.approx(want)
    assert v.spacing_error() == pytest.approx(v.radar.spacing - want)
    assert len(v.error) > 100 and sparkline(v, "spacing error")
    row = vehicle_row(v, v.counts["RADAR_TARGET"].last)
    assert row[COLUMNS.index("desired m")] == f"{want:.2f}"
    v.mode = Mode.ACC_FALLBACK  # the fallback's own headway
    assert v.desired_spacing() == pytest.approx(
        cfg.fallback.standstill + cfg.fallback.headway * v.own.speed)
    assert cfg.fallback.headway != cfg.gains.headway


def test_without_a_config_there_is_none():
    v = replayed(None).vehicles["vcan1"]
    assert v.desired_spacing() is None and not v.error and sparkline(v, "spacing error") == ""


def test_a_vehicle_with_no_frames_says_so():
    view = PlatoonView(["vcan1", "vcan9"])
    assert vehicle_row(view.vehicles["vcan9"], 0.0)[COLUMNS.index("mode")] == "no frames"


def test_one_config_per_vehicle(capsys: pytest.CaptureFixture[str]):
    from cacc.cli.main import main

    assert main(["monitor", "--log", str(LOG), "--config", str(CONFIG), "--config",
                 str(CONFIG)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "--config: 2 configs for 1 vehicles" in err


def test_the_configs_differ_in_what_they_say():
    cfg = load_config(CONFIG)
    wider = dataclasses.replace(cfg, gains=dataclasses.replace(cfg.gains, standstill=9.0))
    a = replayed([cfg]).vehicles["vcan1"].desired_spacing()
    b = replayed([wider]).vehicles["vcan1"].desired_spacing()
    assert a is not None and b is not None
    assert b - a == pytest.approx(9.0 - cfg.gains.standstill)
