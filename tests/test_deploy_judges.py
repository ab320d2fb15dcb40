"""The deployment stage's judges, on text and records as the guest sees them: a candump
capture, ``systemd-analyze security``'s table, the daemon's journal lines, journald's JSON
entries; and the install script taken from docs/deployment.md."""

from __future__ import annotations

import pytest

from cacc_hil.suites import deploy_checks as dc
from cacc_hil.suites.deploy_stage import DEPLOYMENT_DOC, install_script

CAPTURE = """\
(100.000) can0 100#0012010000000000
(100.010) can0 110#0000000000000000
(100.010) can0 100#0013010000000000
(101.300) can0 100#0014000000000000
(101.310) vcan9 100#0015010000000000
(101.320) can0 100#0015000000000000
"""


def test_candump_lines_become_frames_of_their_channel():
    frames = dc.candump_frames(CAPTURE)
    assert [f.frame_id for f in frames] == [0x100, 0x110, 0x100, 0x100, 0x100]
    assert frames[0].wall == 100.0 and frames[0].data == bytes.fromhex("0012010000000000")


def test_the_longest_setpoint_pause_and_the_frame_after_it():
    gap, first = dc.setpoint_gap(dc.candump_frames(CAPTURE), after=99.0)
    assert gap == pytest.approx(1.29)
    assert first is not None and first.wall == 101.3 and not dc.engaged(first.data)
    assert dc.setpoint_gap(dc.candump_frames(CAPTURE), after=101.305) == (0.0, None)


@pytest.mark.parametrize(("data", "on"), [("0012010000000000", True),
                                          ("0012000000000000", False),
                                          ("0012020000000000", False)])
def test_the_engaged_bit(data, on):
    assert dc.engaged(bytes.fromhex(data)) is on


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
        entries.insert(0, _entry(dc.CAN_UP, dc.MSG_JOB_DONE, up))
    assert dc.ordering(entries).ok is ok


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
