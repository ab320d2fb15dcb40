"""The event-driven HIL's plant: closed form between input changes, exact at any instant.

The reference is the offline simulator's fixed-step plant (``Platoon``, e^{A dt} by Van
Loan); where inputs change on its grid the two must agree to rounding, standstill included,
however the event-driven plant splits the intervals. Off the grid, the answer is the
analytic solution of a' = (u(t - D) - a) / tau.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cacc.plant import DelayLine, ExactPlatoon, Platoon

TAUS = [0.067, 0.1, 0.2, 0.5]
DELAYS = [0.15, 0.6, 0.4, 1.0]
DT = 0.001


def _pair(v0: float = 1.0) -> tuple[Platoon, ExactPlatoon]:
    ref, exact = Platoon(TAUS, DT, 1), ExactPlatoon(TAUS, DELAYS, DT)
    x0 = np.array([0.0, -20.0, -40.0, -60.0])
    for p in (ref, exact):
        p.set_state(x0, np.full(4, v0), np.zeros(4))
    return ref, exact


@pytest.mark.parametrize("every", [1, 7, 13, 50])
def test_matches_the_fixed_step_plant_on_its_grid_however_it_is_sampled(every):
    rng = np.random.default_rng(0)
    ref, exact = _pair()
    lines = [DelayLine(round(d / DT)) for d in DELAYS]
    u = np.zeros(4)
    worst = 0.0
    stopped = 0
    for m in range(20_000):
        if m % 10 == 0:  # a new setpoint every 10 ms, braking often enough to stop
            u = rng.uniform(-3.0, 2.0, 4)
            for i in range(4):
                exact.command(i, m * DT, float(u[i]))
        ref.advance(np.array([line.push(float(x)) for line, x in zip(lines, u,
                                                                        strict=True)]), 1)
        stopped += int(np.sum(ref.state[:, 1] == 0.0))
        if m % every == 0:
            exact.advance_to((m + 1) * DT)
            worst = max(worst, float(np.abs(ref.state - exact.state).max()))
    assert stopped > 1000  # the comparison really covers standstill
    assert worst < 1e-9
    assert exact.late_commands == 0


@given(tau=st.floats(0.02, 2.0), delay=st.floats(0.0, 1.0), a0=st.floats(-3.0, 3.0),
       u=st.floats(-3.0, 3.0), h=st.floats(0.0, 3.0))
@settings(max_examples=200, deadline=None)
def test_closed_form_is_the_analytic_solution(tau, delay, a0, u, h):
    p = ExactPlatoon([tau], [delay], DT)
    p.set_state(np.array([5.0]), np.array([100.0]), np.array([a0]))  # far from standstill
    p.command(0, 0.0, u)
    p.advance_to(delay + h)
    # before delay the input is 0: a decays; then it tends to u
    e1 = math.exp(-delay / tau)
    a1 = a0 * e1
    v1 = 100.0 + a0 * tau * (1 - e1)
    x1 = 5.0 + 100.0 * delay + a0 * tau * (delay - tau * (1 - e1))
    e2 = math.exp(-h / tau)
    d = a1 - u
    want = [x1 + v1 * h + u * h * h / 2 + d * tau * (h - tau * (1 - e2)),
            v1 + u * h + d * tau * (1 - e2), u + d * e2]
    assert p.state[0] == pytest.approx(want, rel=1e-9, abs=1e-9)


def test_an_input_acts_after_the_delay_to_the_instant():
    p = ExactPlatoon([0.1], [0.15], DT)
    p.set_state(np.array([0.0]), np.array([10.0]), np.array([0.0]))
    p.command(0, 0.0123, -2.0)
    p.advance_to(0.0123 + 0.15)
    assert p.state[0, 2] == 0.0  # not yet
    p.advance_to(0.0123 + 0.15 + 0.1)
    assert p.state[0, 2] == pytest.approx(-2.0 * (1 - math.exp(-1.0)), rel=1e-12)


def test_a_braking_vehicle_stops_and_is_held():
    p = ExactPlatoon([0.2], [0.0], DT)
    p.set_state(np.array([0.0]), np.array([1.0]), np.array([0.0]))
    p.command(0, 0.0, -3.0)
    p.advance_to(5.0)
    assert p.state[0].tolist()[1:] == [0.0, 0.0]
    x_stop = p.state[0, 0]
    assert 0.1 < x_stop < 1.0  # roughly v^2 / 2a plus the lag's extra distance
    p.advance_to(10.0)
    assert p.state[0, 0] == x_stop


def test_a_dip_below_zero_inside_an_interval_is_caught():
    """Braking hard, then a small positive command: without the check the vehicle would
    roll backwards and forward again within one long interval, ending at v >= 0."""
    ref, exact = Platoon([0.5], DT, 1), ExactPlatoon([0.5], [0.0], DT)
    for p in (ref, exact):
        p.set_state(np.array([0.0]), np.array([0.3]), np.array([-2.0]))
    exact.command(0, 0.0, 0.2)
    for _ in range(8000):
        ref.advance(np.array([0.2]), 1)
    assert ref.state[0, 1] > 0.5  # moving forward again at the end
    exact.advance_to(8.0)  # one interval
    assert exact.state == pytest.approx(ref.state, abs=1e-9)


def test_a_command_given_after_its_effective_time_is_counted():
    p = ExactPlatoon([0.1], [0.01], DT)
    p.advance_to(1.0)
    p.command(0, 0.5, 1.0)
    assert p.late_commands == 1
