"""``Platoon.advance_end`` (the simulator's tick) lands where ``advance`` does.

The fast path keeps only the last plant step's state, in plain floats, when no vehicle can
reach standstill within the interval; otherwise it takes ``advance``'s checked trajectory, in
which a vehicle at rest under a braking command holds still.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cacc.plant import Platoon

TAUS = [0.067, 0.1, 0.5, 0.2]
DT = 0.001  # s, the scenarios' plant step


def pair(v: list[float], a: list[float]) -> tuple[Platoon, Platoon]:
    out = []
    for _ in range(2):
        p = Platoon(TAUS, DT, 10)
        p.set_state(np.array([0.0, -10.0, -20.0, -30.0]), np.array(v), np.array(a))
        out.append(p)
    return out[0], out[1]


@settings(max_examples=200, deadline=None)
@given(
    v=st.lists(st.floats(0.0, 40.0), min_size=4, max_size=4),
    a=st.lists(st.floats(-6.0, 3.0), min_size=4, max_size=4),
    u=st.lists(st.floats(-6.0, 3.0), min_size=4, max_size=4),
    steps=st.integers(1, 10),
)
def test_the_end_state_is_the_trajectorys_last(v, a, u, steps):
    ref, fast = pair(v, a)
    last = ref.advance(np.array(u), steps)[-1]
    fast.advance_end(u, steps)
    np.testing.assert_allclose(fast.state, last, rtol=1e-12, atol=1e-12)


# (speed m/s, accel m/s^2, command m/s^2): near and at standstill, braking or not
STANDSTILL = [(0.0, 0.0, -3.5), (0.001, -1.0, -3.5), (0.05, -3.0, -3.0), (0.0, 0.0, 0.5),
              (0.02, 0.0, -0.1)]


@pytest.mark.parametrize(("v", "a", "u"), STANDSTILL)
def test_near_standstill_it_takes_the_checked_path(v, a, u):
    ref, fast = pair([20.0, v, 20.0, 20.0], [0.0, a, 0.0, 0.0])
    cmd = [0.0, u, 0.0, 0.0]
    for _ in range(30):
        last = ref.advance(np.array(cmd), 10)[-1]
        fast.advance_end(cmd, 10)
        np.testing.assert_allclose(fast.state, last, rtol=1e-12, atol=1e-12)
    assert fast.state[1, 1] >= 0.0  # it never rolls backwards
