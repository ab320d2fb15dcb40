"""The deployment stage's judges, on text and records as the guest sees them: a candump
capture, ``systemd-analyze security``'s table, the daemon's journal lines, journald's JSON
entries; and the install script taken from docs/deployment.md."""

from __future__ import annotations

from pathlib import Path

import pytest

from cacc.config import load_config
from cacc.contract import AccelSetpoint, Codec
from cacc.errors import FrameError
from cacc.modes import Mode
from cacc.profile import Profile
from cacc.profile_load import vehicle_profile
from cacc.vehicle_codec import VehicleCodec
from cacc_hil.suites import deploy_checks as dc
from cacc_hil.suites.deploy_stage import DEPLOYMENT_DOC, install_script

CODEC = Codec()
SETPOINT = CODEC.frame_id("ACC_SETPOINT")
CONTRACT = dc.contract_reader(CODEC)  # vehicle 1's setpoint on can0
ROOT = Path(__file__).resolve().parents[1]
CACC, OFF = int(Mode.CACC), int(Mode.OFF)


def setpoint(mode: int, engaged: bool) -> str:
    return CODEC.encode("ACC_SETPOINT", AccelSetpoint(mode, engaged, False, 0.0)).hex()


# (time, channel, frame ID, payload) as candump -L writes them, from the bus itself (any)
CAPTURE = [
    (100.000, "can0", SETPOINT, setpoint(CACC, True)),
    (100.010, "can0", 0x110, "0000000000000000"),
    (100.010, "can0", SETPOINT, setpoint(CACC, True)),
    (101.300, "can0", SETPOINT, setpoint(CACC, False)),
    (101.310, "vcan9", SETPOINT, setpoint(CACC, True)),
    (101.320, "can0", SETPOINT, setpoint(OFF, False)),
]


@pytest.fixture
def capture(tmp_path):
    path = tmp_path / "can0.log"
    path.write_text("".join(f"({t:.6f}) {ch} {fid:03X}#{data}\n"
                            for t, ch, fid, data in CAPTURE))
    return dc.read_log(path)


def test_the_setpoints_of_the_capture_are_decoded_through_the_dbc(capture):
    sp = dc.setpoints(capture, CONTRACT)
    assert [s.wall for s in sp] == [100.0, 100.01, 101.3, 101.32]  # vcan9's is not can0's
    assert [(s.engaged, s.shutdown) for s in sp] == [(True, False), (True, False),
                                                     (False, False), (False, True)]


def test_the_longest_setpoint_pause_and_the_frame_after_it(capture):
    sp = dc.setpoints(capture, CONTRACT)
    gap, first = dc.setpoint_gap(sp, after=99.0)
    assert gap == pytest.approx(1.29)
    assert first is not None and first.wall == 101.3 and not first.engaged
    assert dc.setpoint_gap(sp, after=101.305) == (0.0, None)


def test_a_setpoint_whose_crc_is_wrong_is_refused(tmp_path):
    bad = bytearray.fromhex(setpoint(CACC, True))
    bad[0] ^= 0xFF
    path = tmp_path / "can0.log"
    path.write_text(f"(1.000000) can0 {SETPOINT:03X}#{bad.hex()}\n")
    with pytest.raises(FrameError):
        dc.setpoints(dc.read_log(path), CONTRACT)


def test_the_sedans_target_is_its_request_frame_on_can0_and_three_interfaces(tmp_path):
    config = tmp_path / "sedan.yaml"  # as the second install block names it
    config.write_text((ROOT / "config/sedan/vehicle1.yaml").read_text())
    target = dc.profile_target(config)
    assert target.unit == "caccd@sedan.service"
    assert target.can_ups == ("can-up@can0.service", "can-up@can1.service",
                              "can-up@can2.service")
    vehicle = VehicleCodec(*_sedan(config))
    rows = []
    # the car's request has no mode bit: disengaged with no command is its shutdown frame
    for k, (mode, engaged, command) in enumerate([(Mode.CACC, True, 0.8),
                                                  (Mode.CACC, False, -0.5),
                                                  (Mode.OFF, False, 0.0)]):
        channel, fid, data = vehicle.encode_setpoint(mode, engaged, False, command, k)
        assert fid == target.setpoint.frame_id and channel == "vehicle"
        rows.append(f"({k}.000000) can0 {fid:03X}#{data.hex()}\n")
    rows.append(f"(9.000000) can1 {fid:03X}#{data.hex()}\n")  # not the request's bus
    path = tmp_path / "candump.log"
    path.write_text("".join(rows))
    sp = dc.setpoints(dc.read_log(path), target.setpoint)
    assert [(s.engaged, s.shutdown) for s in sp] == [(True, False), (False, False),
                                                     (False, True)]


def _sedan(config: Path) -> tuple[Profile, float]:
    cfg = load_config(config)
    return vehicle_profile(cfg)[0], cfg.wheel_radius


@pytest.mark.parametrize(("text", "score"), [
    ("...\n→ Overall exposure level for caccd@vehicle1.service: 1.8 OK 🙂\n", 1.8),
    ("→ Overall exposure level for x.service: 9.6 UNSAFE 😨", 9.6),
    ("Failed to load unit", None),
])
def test_the_exposure_score_is_read_from_the_last_line(text, score):
    assert dc.exposure(text) == score


@pytest.mark.parametrize(("polled", "journal", "ok"), [
    (["OFF", "OFF", "STANDBY", "CACC"], ["OFF", "STANDBY", "CACC"], True),
    (["OFF", "CACC"], ["OFF", "STANDBY", "CACC"], True),  # a poll missed STANDBY
    (["CACC", "OFF"], ["OFF", "STANDBY", "CACC"], False),  # out of the journal's order
    (["OFF", "ACC_FALLBACK"], ["OFF", "STANDBY", "CACC"], False),  # never in the journal
    (["OFF", "OFF"], ["OFF", "STANDBY"], False),  # the text never changed
])
def test_status_text_must_follow_the_journal(polled, journal, ok):
    assert dc.status_follows(polled, journal)[0] is ok


def test_the_modes_of_the_journal_lines():
    lines = [{"event": "ready", "mode": "OFF"}, {"event": "summary", "mode": "OFF"},
             {"event": "mode", "previous": "OFF", "mode": "STANDBY", "code": "INPUTS_FRESH"}]
    assert dc.journal_modes(lines) == ["OFF", "STANDBY"]


def _entry(unit: str, mid: str, usec: int) -> dict[str, str]:
    return {"UNIT": unit, "MESSAGE_ID": mid, "__MONOTONIC_TIMESTAMP": str(usec)}


@pytest.mark.parametrize(("up", "start", "ok"), [(1_000_000, 1_200_000, True),
                                                 (1_300_000, 1_200_000, False),
                                                 (None, 1_200_000, False)])
def test_the_interface_must_be_up_before_the_daemon_starts(up, start, ok):
    entries = [_entry(dc.UNIT, dc.MSG_STARTING, start)]
    if up is not None:
        entries.insert(0, _entry("can-up@can0.service", dc.MSG_JOB_DONE, up))
    assert dc.ordering(entries, dc.UNIT, ("can-up@can0.service",)).ok is ok


@pytest.mark.parametrize(("ups", "ok"), [((1, 2, 3), True), ((1, 2, 5), False),
                                         ((1, None, 3), False)])
def test_every_interface_of_a_drop_in_must_be_up_first(ups, ok):
    names = tuple(f"can-up@can{i}.service" for i in range(3))
    entries = [_entry(n, dc.MSG_JOB_DONE, t * 1_000_000) for n, t in zip(names, ups, strict=True)
               if t is not None] + [_entry("caccd@sedan.service", dc.MSG_STARTING, 4_000_000)]
    check = dc.ordering(entries, "caccd@sedan.service", names, "sedan ordering")
    assert check.ok is ok and check.name == "sedan ordering"


def test_status_mode_reads_the_daemons_status_text():
    assert dc.status_mode("mode=CACC (V2V fresh)") == "CACC"
    assert dc.status_mode("") is None


def test_the_install_script_is_the_deployment_docs_block():
    script = install_script(DEPLOYMENT_DOC.read_text())
    assert script.startswith("#!/bin/bash\nset -euo pipefail\n")
    assert DEPLOYMENT_DOC.read_text().count(script.split("\n", 3)[3]) == 1  # the block as is
    for step in ("pip install predictor_cacc-", "cacc deploy --root /", "systemd-sysusers",
                 "systemctl enable --now can-up@can0", "enable --now caccd@vehicle1",
                 "enable --now cacc-can-logger@can0"):
        assert step in script, step
    assert "sudoedit" not in script  # the stage runs it unattended


def test_a_doc_without_the_block_is_refused():
    with pytest.raises(ValueError, match="no ```sh block"):
        install_script("# Deployment\n\nno commands here\n")


@pytest.mark.parametrize(("code", "stdout", "ok"), [
    (0, '{"ticks": 900, "identical": true, "differing": 0, "first_divergence": null}', True),
    (1, '{"ticks": 900, "identical": false, "differing": 3, '
        '"first_divergence": {"tick": 410}}', True),  # replayed, and said where it differs
    (1, '{"ticks": 0, "identical": false, "differing": 0, "first_divergence": null}', False),
    (2, "", False),  # an error: one line on stderr, no JSON
])
def test_a_log_counts_as_replayed_when_its_ticks_ran(code, stdout, ok):
    assert dc.replayed(code, stdout, "cacc: error: no such file")[0] is ok
