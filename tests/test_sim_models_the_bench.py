"""The offline simulator runs a scenario as the bench does, so that their metrics agree.

On the bench a follower is driven (zero command) until its daemon sees the driver's engage
press in an HMI frame (one every 20 ms, from t = 0), starts bumplessly, and has been
receiving its predecessor's V2V frames (u = 0, standing by) before t = 0.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cacc.scenario import load_scenario
from cacc.sim import driver_ticks, simulate


@pytest.mark.parametrize(("engage_tick", "seen"), [(0, 0), (50, 50), (51, 52), (99, 100)])
def test_followers_engage_at_the_first_hmi_frame_of_the_press(engage_tick, seen):
    sc = dataclasses.replace(load_scenario("paper-5"), engage_tick=engage_tick)
    assert driver_ticks(sc) == (seen, None)
    r = simulate(sc)
    assert np.all(r.u[:seen, 1:] == 0.0)
    assert r.u[seen, 1] == pytest.approx(-0.5)  # vehicle 1 starts too close: the jerk limit


def test_the_driver_brake_takes_over_at_its_hmi_frame():
    sc = dataclasses.replace(load_scenario("experiment-2"), brake_tick=1001)
    assert driver_ticks(sc) == (0, 1002)
    r = simulate(sc)
    assert r.u[1001, 1] != -3.0 and np.all(r.u[1002:, 1] == -3.0)
    assert r.v[-1, 1] == 0.0  # braked to a stop and held


def test_the_first_v2v_frame_after_t0_does_not_jump_the_command():
    """Before t = 0 the follower's predecessor history holds the frames received while
    standing by (u = 0), not the first frame of the run copied into the whole past."""
    r = simulate(load_scenario("paper-5"))
    comm = r.scenario.followers[1].config.comm_delay_ticks
    steps = np.abs(np.diff(r.u[: 3 * comm, 2]))
    assert steps.max() < 0.05, steps


def test_each_follower_engages_at_its_own_daemons_tick():
    """A bench report engages each vehicle when its daemon did: vehicle 1 a tick late
    commands from then on, and the others are as before up to what reaches them from it."""
    sc = load_scenario("paper-5")
    nominal, late = simulate(sc), simulate(sc, engage_ticks=[1, 0, 0, 0])
    assert late.u[0, 1] == 0.0 and late.u[1, 1] == pytest.approx(-0.5)
    comm = sc.followers[1].config.comm_delay_ticks  # until vehicle 1's frames reach 2
    np.testing.assert_array_equal(late.u[:comm + 1, 2:], nominal.u[:comm + 1, 2:])
    assert not np.array_equal(late.u[:, 2], nominal.u[:, 2])
    assert np.array_equal(simulate(sc, engage_ticks=[0, 0, 0, 0]).u, nominal.u)
    with pytest.raises(ValueError, match="3 engage ticks for 4 followers"):
        simulate(sc, engage_ticks=[0, 0, 0])
