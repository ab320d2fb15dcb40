"""The VM stage's verdict says how busy each scenario kept the machine's CPUs: the figure a
time scale (``cacc_hil.platform.pace``) is meant to bound, read beside the scale that gave it."""

from __future__ import annotations

from typing import Any

import pytest

from cacc_hil.suites.vcan_stage import _verdict

RAW_OK = {"ok": True, "output": "ok"}


def _doc(load: dict[str, Any] | None) -> dict[str, Any]:
    result: dict[str, Any] = {"problems": [], "wall_seconds": 450.2, "time_scale": 22.5,
                              "pace": {"rate": 378.3, "reference": 700.0, "capped": False}}
    if load is not None:
        result["load"] = load
    return {"scenarios": {"paper-5": result}, "raw_can_socket_without_capabilities": RAW_OK}


@pytest.mark.parametrize(("load", "says"), [
    ({"machine_busy": 0.326, "bench_cores": 0.443, "steal": 0.0},
     "paper-5: ok (450 s wall at 22.5x: CPUs at 378.3 rounds/s, reference 700; "
     "CPUs 33% busy in the scenario)"),
    # a run the report could not map to the clock has no load figure: nothing is made up
    ({"machine_busy": None, "bench_cores": None, "steal": None},
     "paper-5: ok (450 s wall at 22.5x: CPUs at 378.3 rounds/s, reference 700)"),
    (None, "paper-5: ok (450 s wall at 22.5x: CPUs at 378.3 rounds/s, reference 700)"),
])
def test_the_verdict_gives_the_busy_share_beside_the_scale(load, says):
    code, text = _verdict(_doc(load))
    assert code == 0
    assert text.splitlines()[0] == says
