"""The shared tick step: rings, envelope, history rules."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cacc.config import load_config
from cacc.control import (
    CommandRing,
    Envelope,
    Law,
    PredecessorHistory,
    StepInputs,
    build_controller,
    control_step,
    initial_state,
)

from .conftest import CONFIG

CFG = load_config(CONFIG / "vehicle1.yaml")


def test_command_ring_window_is_newest_first():
    r = CommandRing(3)
    for x in (1.0, 2.0, 3.0, 4.0):
        r.push(x)
    np.testing.assert_array_equal(r.window(), [4.0, 3.0, 2.0])
    assert r.window().flags["C_CONTIGUOUS"]


def test_predecessor_history_places_by_sequence():
    h = PredecessorHistory(3)
    for n in range(10):
        h.place(n, float(n))
    np.testing.assert_array_equal(h.window(10), [9.0, 8.0, 7.0])
    assert h.filled_count == 0


def test_lost_samples_are_held_and_counted_and_late_ones_replace_the_filler():
    h = PredecessorHistory(4)
    for n in (0, 1, 2):
        h.place(n, float(n))
    h.place(5, 5.0)  # 3 and 4 lost
    assert h.filled_count == 2
    np.testing.assert_array_equal(h.window(6), [5.0, 2.0, 2.0, 2.0])
    h.place(3, 3.0)  # arrives late
    np.testing.assert_array_equal(h.window(6), [5.0, 2.0, 3.0, 2.0])


def test_samples_not_yet_received_hold_the_newest():
    h = PredecessorHistory(3)
    h.place(0, 1.0)
    np.testing.assert_array_equal(h.window(3), [1.0, 1.0, 1.0])


def test_before_any_sample_the_history_is_zero():
    np.testing.assert_array_equal(PredecessorHistory(2).window(100), [0.0, 0.0])


@pytest.mark.parametrize(
    "raw,previous,expected",
    [(5.0, 2.4, 2.5), (-9.0, -5.9, -6.0), (1.0, 0.0, 0.5), (-1.0, 0.0, -0.5), (0.2, 0.0, 0.2)],
)
def test_envelope_table(raw, previous, expected):
    assert Envelope(-6.0, 2.5, 0.5).limit(raw, previous) == expected


def step(ctrl, state, **kw):
    base = dict(spacing=20.0, speed=10.0, pred_speed=10.0, accel=0.0, pred_accel=0.0,
                pred_index=0)
    base.update(kw)
    return control_step(ctrl, state, StepInputs(**base))


def test_equilibrium_commands_zero():
    ctrl = build_controller(CFG)
    state = initial_state(ctrl)
    for k in range(50):
        _, u = step(ctrl, state, pred_index=k)
        assert u == pytest.approx(0.0, abs=1e-12)


def test_history_holds_the_clamped_command():
    ctrl = build_controller(CFG)
    state = initial_state(ctrl)
    _, u = step(ctrl, state, spacing=200.0)  # far behind: the law asks for a lot
    assert u == pytest.approx(ctrl.envelope.max_step)
    assert state.ego.newest == u and state.limited_ticks == 1


def test_hold_slot_repeats_what_the_actuator_holds():
    ctrl = build_controller(CFG)
    state = initial_state(ctrl)
    _, u = step(ctrl, state, spacing=19.0)
    state.hold_slot()
    np.testing.assert_array_equal(state.ego.window()[:2], [u, u])


def test_non_finite_law_output_holds_previous_command():
    ctrl = build_controller(CFG)
    state = initial_state(ctrl)
    _, u0 = step(ctrl, state, spacing=19.0)
    _, u1 = step(ctrl, state, spacing=math.nan)
    assert u1 == u0


def test_acc_law_ignores_predecessor_acceleration_and_history():
    ctrl = build_controller(CFG)
    a, b = initial_state(ctrl), initial_state(ctrl)
    b.pred.place(0, 3.0)
    _, ua = step(ctrl, a, law=Law.ACC, pred_accel=0.0, pred_index=1)
    _, ub = step(ctrl, b, law=Law.ACC, pred_accel=5.0, pred_index=1)
    assert ua == ub


@given(spacing=st.floats(-1e3, 1e3), speed=st.floats(-100, 100), accel=st.floats(-50, 50),
       law=st.sampled_from(list(Law)))
def test_output_never_leaves_the_envelope(spacing, speed, accel, law):
    ctrl = build_controller(CFG)
    state = initial_state(ctrl)
    for _ in range(3):
        prev = state.command
        _, u = step(ctrl, state, spacing=spacing, speed=speed, accel=accel, law=law, target=-9.0)
        env = ctrl.envelope
        assert math.isfinite(u) and env.accel_min <= u <= env.accel_max
        assert abs(u - prev) <= env.max_step + 1e-12
