"""The fault catalogue's time gap (``catalogue.min_time_gap``): the smallest spacing over
own speed while under way; a vehicle stopping or standing gives no time gap, however close
it is. The table shows it beside the minimum spacing."""

from __future__ import annotations

import numpy as np
import pytest

from cacc_hil.suites.catalogue import TIME_GAP_MIN_SPEED, Row, min_time_gap, table

CASES = [
    # case, spacing m, own speed m/s, min time gap s
    ("cruising on a 1 s gap plus 10 m", [30.0, 30.0], [20.0, 20.0], 1.5),
    ("the closest moment under way", [30.0, 18.0, 12.0], [20.0, 12.0, 6.0], 1.5),
    ("a gap closing at speed", [30.0, 22.0], [20.0, 20.0], 1.1),
    ("standing is no time gap", [9.4, 9.4], [0.0, 0.0], None),
    ("crawling below the speed for it neither", [9.6, 9.4],
     [TIME_GAP_MIN_SPEED / 2, 0.0], None),
    ("a lost sample is skipped", [np.nan, 20.0], [10.0, 10.0], 2.0),
]


@pytest.mark.parametrize(("spacing", "speed", "gap"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_min_time_gap(spacing: list[float], speed: list[float], gap: float | None) -> None:
    got = min_time_gap(np.array(spacing), np.array(speed))
    assert got == (None if gap is None else pytest.approx(gap))


def test_the_table_shows_it_beside_the_spacing() -> None:
    row = Row(name="braking-v2v-loss", fault="v2v loss", expected="ACC_FALLBACK",
              reaction="mode", modes_expected=["CACC"], modes=["CACC"], min_spacing_m=9.81,
              min_time_gap_s=1.47, evidence="100 frames touched")
    stopped = Row(name="stood", fault="x", expected="y", reaction="none", modes_expected=[],
                  min_spacing_m=9.4, evidence="1 frames touched")
    text = table([row, stopped])
    assert "| 9.81 m | 1.47 s |" in text and "| 9.40 m | – |" in text
