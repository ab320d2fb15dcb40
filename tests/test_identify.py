"""``cacc identify``: the actuation's D, tau and K recovered from logs of a known actuator,
written into a config with its comments kept, and a log that cannot identify refused in
one line."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from cacc.cli.main import main
from cacc.config import load_config
from cacc.contract import channel_name
from cacc.simlog import Actuator, write_actuator_log

from .conftest import CONFIG

TICK = 0.01  # s


@pytest.fixture
def config(tmp_path):
    path = tmp_path / "vehicle1.yaml"
    shutil.copy(CONFIG / "vehicle1.yaml", path)
    return path


def identified(capsys, log, config, *more) -> dict:
    assert main(["identify", str(log), "--config", str(config), "--json", *more]) == 0
    return json.loads(capsys.readouterr().out)


# (tau, D): the paper's vehicles, two slower ones and a very slow one; IMU noise 0.03 m/s^2
# and a 0.01 m/s^2 quantisation on top of the DBC's
@pytest.mark.parametrize(("tau", "delay"), [(0.067, 0.15), (0.1, 0.6), (0.2, 0.4), (0.5, 1.0)])
def test_a_known_actuator_is_recovered(tmp_path, capsys, config, tau, delay):
    log = write_actuator_log(tmp_path / "run.log", Actuator(tau, delay), seed=3)
    d = identified(capsys, log, config)
    assert abs(d["delay"] - delay) <= TICK
    assert d["tau"] == pytest.approx(tau, rel=0.10)
    assert d["gain"] == pytest.approx(1.0, abs=0.05) and d["unit_gain"]
    assert d["delay_ci95"][0] <= d["delay"] <= d["delay_ci95"][1]
    assert d["vaf_percent"] > 95.0 and d["samples"] > 1000


def test_a_gain_other_than_one_is_measured_and_said(tmp_path, capsys, config):
    log = write_actuator_log(tmp_path / "run.log", Actuator(0.1, 0.3, gain=0.8), seed=4)
    assert main(["identify", str(log), "--config", str(config)]) == 0
    out = capsys.readouterr().out
    assert "warning: K differs from 1" in out
    d = identified(capsys, log, config)
    assert d["gain"] == pytest.approx(0.8, rel=0.05) and not d["unit_gain"]


def test_a_gzipped_log_reads_the_same(tmp_path, capsys, config):
    import gzip

    log = write_actuator_log(tmp_path / "run.log", Actuator(0.1, 0.6), seed=5)
    gz = tmp_path / "run.log.gz"
    gz.write_bytes(gzip.compress(log.read_bytes()))
    assert identified(capsys, gz, config)["delay"] == identified(capsys, log, config)["delay"]


def test_write_puts_d_on_the_tick_and_tau_into_the_config_keeping_comments(tmp_path, capsys,
                                                                           config):
    log = write_actuator_log(tmp_path / "run.log", Actuator(0.12, 0.343), seed=6)
    before = config.read_text()
    assert main(["identify", str(log), "--config", str(config), "--write"]) == 0
    out = capsys.readouterr().out
    assert "rounded to the 0.01 s tick" in out and "config check: ok" in out
    cfg = load_config(config)
    assert cfg.ego.delay_ticks == 34 and cfg.ego.tau == pytest.approx(0.12, rel=0.1)
    after = config.read_text()
    comments = [ln.split("#", 1)[1] for ln in before.splitlines() if "#" in ln]
    assert comments == [ln.split("#", 1)[1] for ln in after.splitlines() if "#" in ln]
    changed = [(a, b) for a, b in zip(before.splitlines(), after.splitlines(), strict=True)
               if a != b]
    assert [a.split(":")[0].strip() for a, _ in changed] == ["tau", "delay"]
    assert main(["check-config", str(config)]) == 0


def test_the_plot_shows_the_fit(tmp_path, capsys, config):
    log = write_actuator_log(tmp_path / "run.log", Actuator(0.1, 0.3), seed=7)
    png = tmp_path / "fit.png"
    identified(capsys, log, config, "--plot", str(png))
    assert png.stat().st_size > 10_000


def constant(duration: float) -> np.ndarray:
    return np.full(round(duration / TICK), 0.5)


def bang_bang(duration: float) -> np.ndarray:
    """Between the config's limits, 2 s each: a controller saturated throughout."""
    k = np.arange(round(duration / TICK))
    return np.where((k // 200) % 2 == 0, 2.5, -6.0)


# each a log a user might hand over: one line, no fit, a non-zero exit (2: not a log at all)
@pytest.mark.parametrize(("make", "needle", "code"), [
    (lambda p: write_actuator_log(p, Actuator(0.1, 0.3), commands=constant(60.0)),
     "poor excitation", 1),
    (lambda p: write_actuator_log(p, Actuator(0.1, 0.3), duration=8.0), "too short", 1),
    (lambda p: write_actuator_log(p, Actuator(0.1, 0.3), commands=bang_bang(60.0)),
     "acceleration limit", 1),
    (lambda p: write_actuator_log(p, Actuator(0.1, 0.3), engaged=False),
     "no engaged setpoints", 1),
    (lambda p: write_actuator_log(p, Actuator(0.1, 0.3), imu=False), "no IMU_ACCEL frames", 1),
    (lambda p: p.write_text("(1700000000.000000) vcan1 130#0000000000000000\n"),
     "no ACC_SETPOINT frames", 1),
    (lambda p: p.write_text("not a log at all\n"), "not a readable CAN log", 2),
])
def test_a_log_that_cannot_identify_is_refused_in_one_line(tmp_path, capsys, config, make,
                                                           needle, code):
    log = tmp_path / "bad.log"
    make(log)
    assert main(["identify", str(log), "--config", str(config)]) == code
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and "Traceback" not in err[0], err


def test_a_config_that_fails_its_check_is_refused(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("vehicle: {id: 1}\n")
    log = write_actuator_log(tmp_path / "run.log", Actuator(0.1, 0.3))
    assert main(["identify", str(log), "--config", str(bad)]) == 2
    assert "is required" in capsys.readouterr().err


# the identification scenario: vehicle 1's actuator differs from its config (a model
# mismatch the controller does not know), vehicle 2's is as its config says
TRUTH = {1: (0.1, 0.35), 2: (0.1, 0.6)}


def test_a_simulated_platoon_run_identifies_the_vehicles_not_their_configs(tmp_path, capsys):
    assert main(["simulate", "--scenario", "identify", "--out", str(tmp_path), "--no-plots",
                 "--candump", str(tmp_path / "logs")]) == 0
    capsys.readouterr()
    for i, (tau, delay) in TRUTH.items():
        log = tmp_path / "logs" / f"{channel_name(i)}.log"
        d = identified(capsys, log, CONFIG / f"vehicle{i}.yaml")
        assert abs(d["delay"] - delay) <= TICK, (i, d)
        assert d["tau"] == pytest.approx(tau, rel=0.10), (i, d)
        assert d["gain"] == pytest.approx(1.0, abs=0.05), (i, d)
