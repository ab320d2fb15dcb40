"""``cacc identify`` on the bench's own logs: the identification scenario, whose vehicle 1
has an actuator its config does not know (tau 0.1 s, D 0.35 s against 0.067 s, 0.3 s), is
identified to the emulated vehicle's values, and ``--write`` leaves a config that checks.

Only vehicle 1 is held to the bounds here: vehicle 2 gets the steps through vehicle 1's
string-stable response, too smooth to separate its tau from its D within 10 % every run
(its interval says so); the simulated run holds it to them (``test_identify``)."""

from __future__ import annotations

import json
import shutil

import pytest

from cacc.cli.main import main
from cacc.config import load_config

from .conftest import CONFIG
from .test_identify import TICK, TRUTH

pytestmark = [pytest.mark.processes, pytest.mark.slow]


@pytest.fixture(scope="module")
def bench_logs(bench_pool):
    run, _report = bench_pool.get("identify")
    return {int(p.stem.removeprefix("vcan")): p for p in run.logs}


def test_the_bench_log_identifies_the_emulated_actuator(bench_logs, capsys):
    vehicle = 1
    tau, delay = TRUTH[vehicle]
    assert main(["identify", str(bench_logs[vehicle]), "--config",
                 str(CONFIG / f"vehicle{vehicle}.yaml"), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert abs(d["delay"] - delay) <= TICK, d
    assert d["tau"] == pytest.approx(tau, rel=0.10), d
    assert d["gain"] == pytest.approx(1.0, abs=0.05), d


def test_write_then_check_config(bench_logs, tmp_path, capsys):
    cfg = tmp_path / "vehicle1.yaml"
    shutil.copy(CONFIG / "vehicle1.yaml", cfg)
    assert main(["identify", str(bench_logs[1]), "--config", str(cfg), "--write"]) == 0
    capsys.readouterr()
    assert main(["check-config", str(cfg)]) == 0
    assert load_config(cfg).ego.delay_ticks == 35
