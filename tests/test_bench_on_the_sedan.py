"""The bench end to end on the sedan profile: every follower on three channels (its
powertrain, its radar's CAN, the V2V gateway), the car's own frames with their checksums;
paper-5 and experiment-2 pass the same acceptance checks as on the default profile, and the
recordings decode with the profile's DBCs as cantools reads them."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from cacc.profile import shipped_dir
from cacc_hil.report import acceptance
from cacc_hil.report.record import BenchReport
from cacc_hil.run import BenchRun

pytestmark = [pytest.mark.processes, pytest.mark.slow]

Run = tuple[BenchRun, BenchReport]


@pytest.fixture(scope="module")
def sedan_paper5(bench_pool) -> Run:  # type: ignore[no-untyped-def]
    return bench_pool.get("sedan-paper-5")  # type: ignore[no-any-return]


@pytest.fixture(scope="module")
def sedan_experiment2(bench_pool) -> Run:  # type: ignore[no-untyped-def]
    return bench_pool.get("sedan-experiment-2")  # type: ignore[no-any-return]


def test_paper5_on_the_sedan_passes_the_acceptance_checks(sedan_paper5: Run) -> None:
    run, report = sedan_paper5
    assert acceptance.paper5(run, report) + acceptance.overloads(report) == []
    assert acceptance.processes(run, report) + acceptance.frames(report) == []


def test_experiment2_on_the_sedan_passes_the_acceptance_checks(sedan_experiment2: Run) -> None:
    run, report = sedan_experiment2
    assert acceptance.experiment2(run, report) + acceptance.overloads(report) == []
    assert acceptance.processes(run, report) + acceptance.frames(report) == []


def test_every_follower_ran_on_three_channels_with_the_cars_frames(sedan_paper5: Run) -> None:
    run, report = sedan_paper5
    assert run.buses == [[f"vcan{n}", f"vcan{n}-radar", f"vcan{n}-v2v"] for n in range(1, 5)]
    for name, f in report.frames.items():
        assert {"ACC_REQUEST", "WHEEL_SPEEDS", "ESP_STATUS", "ACC_BUTTONS", "PEDALS",
                "RADAR_TRACK", "V2V_IN", "V2V_OUT", "CACC_STATUS"} <= set(f.counts), name
        assert "ACC_SETPOINT" not in f.counts and "RADAR_TARGET" not in f.counts


def decoded(log: Path, dbc: Path) -> str:
    """``cantools decode`` of a recording, as an integrator would read it."""
    text = log.read_text()
    done = subprocess.run([sys.executable, "-m", "cantools", "decode", "--no-strict", str(dbc)],
                          input=text, capture_output=True, text=True, check=True)
    return done.stdout


def test_the_recordings_decode_with_the_profiles_dbcs(sedan_experiment2: Run) -> None:
    run, _report = sedan_experiment2
    logs = {p.stem: p for p in run.logs}
    dbc = shipped_dir("dbc") / "sedan"
    vehicle = decoded(logs["vcan1"], dbc / "sedan_pt.dbc")
    assert "ACC_REQUEST(" in vehicle and "ACC_ENABLED: 1" in vehicle
    assert "WHEEL_SPEEDS(" in vehicle and "CRUISE_BUTTONS: RES_ACCEL" in vehicle  # engage
    radar = decoded(logs["vcan1-radar"], dbc / "sedan_radar.dbc")
    assert "RADAR_TRACK(" in radar and "TRACK_VALID: 1" in radar


def test_the_recordings_replay_through_the_profile_identically(
        sedan_experiment2: Run, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from cacc.cli.main import main

    run, _report = sedan_experiment2
    logs = [str(run.capture(0, k)) for k in range(3)]  # the profile's channel order
    # the bench ran the scenario's config on the sedan (cacc bench --profile sedan)
    text = Path(run.scenario.followers[0].config.source).read_text() + "profile: sedan\n"
    config = tmp_path / "vehicle1.yaml"
    config.write_text(text)
    assert main(["replay", *logs, "--config", str(config)]) == 0
    assert "ticks replayed" in capsys.readouterr().out
    config.write_text(text.replace("  b: 12.5", "  b: 12.0"))  # the replay sees a change
    assert main(["replay", *logs, "--config", str(config)]) == 1
    assert "setpoints differ" in capsys.readouterr().out


def test_identify_fits_the_actuation_from_the_cars_own_frames(
        sedan_experiment2: Run, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import json

    from cacc.cli.main import main

    run, _report = sedan_experiment2
    logs = [str(run.capture(0, k)) for k in range(3)]
    config = tmp_path / "vehicle1.yaml"
    config.write_text(Path(run.scenario.followers[0].config.source).read_text()
                      + "profile: sedan\n")
    assert main(["identify", *logs, "--config", str(config), "--json"]) == 0
    fit = json.loads(capsys.readouterr().out)
    # the bench's vehicle 1: D 0.3 s, tau 0.067 s, gain 1; the ESP's 0.01 m/s^2 resolution
    assert abs(fit["delay"] - 0.3) < 0.01 and abs(fit["tau"] - 0.067) < 0.005
