"""The VM stage's verdict says how busy each scenario kept the machine's CPUs: the figure a
time scale (``cacc_hil.platform.pace``) is meant to bound, read beside the scale that gave it."""

from __future__ import annotations

import pytest

from cacc_hil.platform.pace import Pace
from cacc_hil.suites.stage_record import StageLoad
from cacc_hil.suites.vcan_stage import _verdict

from .reporttools import scenario_result, stage


def _doc(load: StageLoad | None):
    return stage({"paper-5": scenario_result(
        wall_seconds=450.2, time_scale=22.5, pace=Pace(378.3, 700.0, 12.0, 22.5, False),
        load=load)})


@pytest.mark.parametrize(("load", "says"), [
    (StageLoad(0.326, 0.443, 0.0),
     "paper-5: ok (450 s wall at 22.5x: CPUs at 378.3 rounds/s, reference 700; "
     "CPUs 33% busy in the scenario)"),
    # a run the report could not map to the clock has no load figure: nothing is made up
    (StageLoad(None, None, None),
     "paper-5: ok (450 s wall at 22.5x: CPUs at 378.3 rounds/s, reference 700)"),
    (None, "paper-5: ok (450 s wall at 22.5x: CPUs at 378.3 rounds/s, reference 700)"),
])
def test_the_verdict_gives_the_busy_share_beside_the_scale(load, says):
    code, text = _verdict(_doc(load))
    assert code == 0
    assert text.splitlines()[0] == says
