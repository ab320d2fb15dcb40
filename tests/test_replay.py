"""cacc replay: a committed bench log recomputes bit for bit, and any change shows."""

from __future__ import annotations

import json
from pathlib import Path

import can
import pytest
import yaml

from cacc.cli.main import main
from cacc.config import load_config
from caccd import replay as replay_mod
from caccd import step

from .conftest import CONFIG

# experiment-2's first 25 s on the bench (vehicle 1's channel): engage, the leader's start
# and cruise. Recorded with the daemon and config of this tree; re-record it with
# `cacc bench --scenario experiment-2` when the frame layout or the controller changes on
# purpose (its first 25 s of logs/vcan1.log, gzip -9). Last recorded when RADAR_TARGET gained
# its TargetId; it carries CACC_MODE_CHANGE too.
LOG = Path(__file__).parent / "data" / "experiment-2-vcan1.log.gz"
VEHICLE1 = str(CONFIG / "vehicle1.yaml")


def messages() -> list[can.Message]:
    with can.LogReader(str(LOG)) as reader:
        return list(reader)


def test_committed_log_replays_identically(capsys):
    assert main(["replay", str(LOG), "--config", VEHICLE1]) == 0
    out = capsys.readouterr().out
    assert "identical" in out and "warning" not in out
    ticks = int(out.split(": ")[1].split()[0])
    assert ticks > 2000  # 100 Hz over 25 s, less the daemon's start-up


def test_the_replay_walks_through_the_recorded_mode_changes():
    res = replay_mod.replay(messages(), load_config(VEHICLE1))
    modes = [m for _, m, _ in res.mode_changes]
    assert modes[:2] == ["STANDBY", "CACC"]
    assert res.identical and res.max_accel_error == 0.0


def test_a_changed_config_diverges_with_a_readable_diff(tmp_path, capsys):
    doc = yaml.safe_load(Path(VEHICLE1).read_text())
    doc["controller"]["b"] = 12.0  # was 12.5
    cfg = tmp_path / "vehicle1-b12.yaml"
    cfg.write_text(yaml.safe_dump(doc))
    assert main(["replay", str(LOG), "--config", str(cfg)]) == 1
    out = capsys.readouterr().out
    assert "setpoints differ" in out and "first divergence at tick" in out
    assert "recorded: mode CACC" in out and "replayed: mode CACC" in out


def test_a_changed_controller_step_is_caught(monkeypatch):
    original = step.control_step

    def biased(ctrl, st, x):  # type: ignore[no-untyped-def]
        s, command = original(ctrl, st, x)
        return s, command + 0.002  # two DBC resolution steps

    monkeypatch.setattr(step, "control_step", biased)
    res = replay_mod.replay(messages(), load_config(VEHICLE1))
    assert not res.identical
    assert res.first is not None and res.first.recorded.mode == 2  # first CACC tick
    assert res.max_accel_error == pytest.approx(0.002, abs=0.0015)


def test_json_output(tmp_path, capsys):
    assert main(["replay", str(LOG), "--config", VEHICLE1, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["identical"] and doc["differing"] == 0 and doc["first_divergence"] is None


def test_a_log_cut_after_the_daemon_started_warns():
    msgs = messages()
    res = replay_mod.replay(msgs[len(msgs) // 2:], load_config(VEHICLE1))
    assert any("the daemon was already running" in w for w in res.warnings)


@pytest.mark.parametrize("rx, available, expected", [
    ([5, 9, 14], [20, 24, 29], [20, 24, 29]),  # nothing slipped in: start 15
    ([5, 9, 14], [21, 24, 30], [20, 24, 29]),  # a frame after sampling at ticks 0 and 2
    ([60, 2, 7], [70, 76, 81], [70, 76, 81]),  # RxCount wraps at 64
])
def test_consumed_counts(rx, available, expected):
    recs = [replay_mod.TickRecord(i, 0.0, i, r, None) for i, r in enumerate(rx)]  # type: ignore[arg-type]
    assert replay_mod._consumed(recs, available, [], 64) == expected


@pytest.mark.parametrize("content, needle", [
    (None, "no such log file"),
    ("not a log line\n", "not a readable CAN log"),
    ("(1.000000) vcan1 110#0011223344556677\n", "no daemon ticks"),
])
def test_bad_input_is_one_clear_line(tmp_path, capsys, content, needle):
    path = tmp_path / "x.log"
    if content is not None:
        path.write_text(content)
    code = main(["replay", str(path), "--config", VEHICLE1])
    captured = capsys.readouterr()
    assert code != 0
    assert needle in captured.out + captured.err
    assert "Traceback" not in captured.err
