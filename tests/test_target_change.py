"""Another vehicle as the radar's target is a change of traffic, not a fault: a cut-in or
cut-out falls back to ACC inside the transition envelope and comes back to CACC only after
V2V has been good for the return delay against the new target; only a gap that the
envelope's braking cannot hold ends in a takeover."""

from __future__ import annotations

import numpy as np
import pytest

from cacc.modes import Code, Mode

from .harness import Harness, code


def cacc(h: Harness) -> None:
    h.engage()
    h.step(100)
    assert h.outputs[-1].mode is Mode.CACC


@pytest.mark.parametrize(("spacing", "expected"), [
    (14.0, Code.TARGET_CUT_IN),  # a nearer vehicle: a cut-in
    (35.0, Code.TARGET_CUT_OUT),  # a farther one: the predecessor left
])
def test_another_target_falls_back_to_acc_with_its_code(h, spacing, expected):
    cacc(h)
    h.script.target_id, h.script.spacing = 7, spacing
    out = h.step()
    assert out.mode is Mode.ACC_FALLBACK and code(out) is expected
    assert not out.takeover
    assert h.svc.inputs.radar.counts.get("implausible", 0) == 0


def test_the_change_is_jerk_limited(h):
    h.script.spacing = 25.0  # CACC closes 5 m: a command to blend from
    cacc(h)
    before = h.outputs[-1].command
    h.script.target_id, h.script.spacing = 7, 14.0
    cmds = [h.step().command for _ in range(200)]
    steps = np.abs(np.diff([before, *cmds]))
    assert np.all(steps <= h.cfg.limits.transition_jerk * h.cfg.ts + 1e-12)
    assert min(cmds) < before - 0.5  # ACC opens the gap the cut-in left


def test_cacc_returns_only_after_the_return_delay_from_the_change(h):
    cacc(h)
    h.script.target_id, h.script.spacing = 7, 30.0
    h.step()
    delay = h.cfg.return_delay_ticks
    modes = [h.step().mode for _ in range(delay + 1)]
    back = modes.index(Mode.CACC)
    # V2V was good all along: the count starts again at the change
    assert back == delay - 1 and code(h.outputs[-(delay + 1) + back]) is Code.V2V_RESTORED


def test_a_change_in_acc_restarts_the_return_count(h):
    cacc(h)
    h.step(int(h.cfg.timeouts.v2v) + 2, v2v=False)
    assert h.outputs[-1].mode is Mode.ACC_FALLBACK
    delay = h.cfg.return_delay_ticks
    h.step(delay // 2)  # V2V back: half the return delay
    h.script.target_id, h.script.spacing = 7, 30.0
    modes = [h.step().mode for _ in range(delay)]
    assert Mode.CACC not in modes[:-1]  # counted from the change, not from V2V's return


def test_a_jump_under_the_same_id_is_still_a_glitch(h):
    cacc(h)
    h.script.spacing = 28.0  # 8 m in one cycle, the same target
    out = h.step()
    assert out.mode is Mode.CACC and h.svc.inputs.radar.counts["implausible"] == 1


@pytest.mark.parametrize(("spacing", "closing", "takeover"), [
    (14.0, 2.0, False),  # room to brake: ACC opens the gap
    (6.0, 8.0, True),  # 8 m/s at 6 m: even -6 m/s^2 cannot keep 2 m
])
def test_a_close_cut_in_requests_a_takeover_only_when_the_gap_cannot_be_held(
        h, spacing, closing, takeover):
    cacc(h)
    h.script.target_id, h.script.spacing = 7, spacing
    h.script.pred_speed = h.script.speed - closing
    out = h.step()
    assert out.takeover is takeover
    if takeover:
        assert out.mode is Mode.SAFE_STOP and code(out) is Code.TARGET_TOO_CLOSE
        cmds = [h.step().command for _ in range(300)]
        # braking at the envelope's limit, not the gentle stop's
        assert min(cmds) == pytest.approx(h.cfg.limits.accel_min, abs=1e-6)
    else:
        assert out.mode is Mode.ACC_FALLBACK


def test_a_closing_target_is_not_judged_while_disengaged(h):
    h.step(3)
    h.script.pred_speed = h.script.speed - 8.0
    h.script.target_id, h.script.spacing = 7, 6.0
    assert h.step(5).mode is Mode.STANDBY


def test_acc_follows_a_cut_in_at_once_and_opens_its_gap_gradually(h):
    cacc(h)
    h.script.target_id, h.script.spacing = 7, 12.0  # 18 m short of ACC's 2 s at 10 m/s
    h.step()
    deficit = h.svc.state.gap_deficit
    assert deficit == pytest.approx(h.cfg.gains.standstill + 2.0 * 10.0005 - 12.0, abs=0.02)
    cmds = [h.step().command for _ in range(100)]
    # the reference opens at fallback.gap_opening: 1 m/s, 0.01 m a tick
    assert h.svc.state.gap_deficit == pytest.approx(deficit - 100 * 0.01, abs=0.02)
    assert min(cmds) > -1.0  # not the law's braking for the whole 18 m at once


def test_while_opening_acc_brakes_no_harder_than_iso(h):
    cacc(h)
    h.script.target_id, h.script.spacing = 7, 15.0
    h.script.pred_speed = h.script.speed - 5.0  # closing at 5 m/s: room to brake (6.4 m left)
    out = h.step()
    assert out.mode is Mode.ACC_FALLBACK and not out.takeover
    cmds = [h.step().command for _ in range(300)]
    assert min(cmds) == pytest.approx(h.cfg.limits.open_decel)  # ISO's, not accel_min


def test_cacc_waits_for_the_gap_to_open(h):
    cacc(h)
    h.script.target_id, h.script.spacing = 7, 12.0
    h.step(h.cfg.return_delay_ticks + 100)
    assert h.svc.state.opening and h.outputs[-1].mode is Mode.ACC_FALLBACK  # V2V good: waits
    while h.script.spacing < 31.0:  # the gap opens past r + 2 s at 10 m/s, V2V good all along
        h.script.spacing += 0.5
        out = h.step()
    assert not h.svc.state.opening and out.mode is Mode.CACC


def test_each_change_is_a_typed_event_line_in_any_mode(h, caplog):
    from caccd import logs
    from caccd.events import TargetChanged, read

    cacc(h)
    h.step(int(h.cfg.timeouts.v2v) + 2, v2v=False)  # ACC: no mode change will say it
    caplog.clear()
    with caplog.at_level("INFO"):
        h.script.target_id, h.script.spacing = 7, 30.0
        out = h.step()
    assert out.reason is None and out.mode is Mode.ACC_FALLBACK
    lines = [logs.line(level="INFO", event=r.getMessage(), **r.fields)  # type: ignore[attr-defined]
             for r in caplog.records if hasattr(r, "fields")]
    events = [e for line in lines if isinstance(e := read(line), TargetChanged)]
    assert [(e.previous, e.target, e.code) for e in events] == [(1, 7, Code.TARGET_CUT_OUT)]
