"""The units under a real systemd: a Debian guest booted with systemd as init, the wheel
built from this checkout installed by docs/deployment.md's own commands, then every check
of ``cacc_hil.suites.deploy_checks`` (READY, Status:, the journal's event lines, watchdog
and restart with the drive-by-wire's fallback on the bus, a clean stop with the disengaged
setpoint last, can-up@ first, the logger's log replayed, the security exposure); then the
document's second block, the sedan on three buses, and its daemon's READY, ordering (three
can-up@ first) and stop.

Skipped, with the reason, where there is no VM tooling or no mmdebstrap (``.ci/run``
installs both)."""

from __future__ import annotations

import json
import time

import pytest

from cacc_hil.suites import deploy_stage
from cacc_hil.suites.deploy_checks import EXPOSURE_MAX

pytestmark = [pytest.mark.processes, pytest.mark.slow, pytest.mark.systemd]

CHECKS = ("ready", "ordering", "status", "events", "watchdog", "security", "stop", "logger",
          "sedan install", "sedan ready", "sedan ordering", "sedan stop")


@pytest.fixture(scope="module")
def stage(tmp_path_factory):  # type: ignore[no-untyped-def]
    why = deploy_stage.unavailable()
    if why:
        pytest.skip(f"deployment stage skipped: {why}")
    out = tmp_path_factory.mktemp("deploy-stage")
    t0 = time.monotonic()
    done = deploy_stage.run(out)
    print(f"deployment stage: {time.monotonic() - t0:.0f} s wall\n"
          f"{deploy_stage.summary(out)}")
    out = out / "stage"
    assert (out / "deploy.json").exists(), deploy_stage.summary(out.parent) + done.stderr[-2000:]
    return out, {c["name"]: c for c in json.loads((out / "deploy.json").read_text())["checks"]}


def test_the_readme_install_ran_in_the_guest(stage):
    out, _ = stage
    assert (out / "install.rc").read_text().strip() == "0", \
        (out / "install.log").read_text()[-3000:]


@pytest.mark.parametrize("name", CHECKS)
def test_each_check_passed_under_systemd(stage, name):
    _, checks = stage
    assert name in checks, sorted(checks)
    assert checks[name]["ok"], checks[name]["detail"]


def test_the_exposure_score_is_recorded_and_within_its_bound(stage):
    out, checks = stage
    assert "Overall exposure level" in (out / "security.txt").read_text()
    score = float(checks["security"]["detail"].split()[1])
    assert score <= EXPOSURE_MAX


def test_the_sedans_daemon_waited_for_each_of_its_three_buses(stage):
    _, checks = stage
    detail = checks["sedan ordering"]["detail"]
    assert all(f"can-up@{i}.service finished" in detail for i in ("can0", "can1", "can2"))
