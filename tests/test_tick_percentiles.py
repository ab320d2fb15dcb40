"""The tick statistics' percentiles are np.percentile's, bit for bit, at a tenth of the cost.

The daemon refreshes the lateness and compute percentiles of its last 1000 ticks inside a
tick, so what they cost shows up in the compute time they report. ``caccd.stats.percentiles``
reads the same order statistics out of one partition and interpolates as numpy does.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from caccd.stats import DeadlineStats, Ring, percentiles

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)
samples = hnp.arrays(np.float64, st.integers(1, 1500), elements=finite)
levels = st.lists(st.floats(min_value=0.0, max_value=100.0), min_size=1, max_size=5)


@settings(max_examples=300, deadline=None)
@given(samples, levels)
def test_equal_to_numpy(values: np.ndarray, qs: list[float]) -> None:
    expected = [float(x) for x in np.percentile(values, qs)]
    assert percentiles(values.copy(), qs) == expected


@pytest.mark.parametrize(("values", "qs", "expected"), [
    ([3.0], (0, 50, 99, 100), [3.0, 3.0, 3.0, 3.0]),
    ([1.0, 2.0], (0, 25, 50, 75, 100), [1.0, 1.25, 1.5, 1.75, 2.0]),
    ([4.0, 1.0, 3.0, 2.0], (50,), [2.5]),
    (list(range(1000)), (50, 99, 99.9), [499.5, 989.01, 998.001]),
])
def test_table(values: list[float], qs: tuple[float, ...], expected: list[float]) -> None:
    got = percentiles(np.array(values, dtype=float), qs)
    assert got == pytest.approx(expected, rel=1e-12)


def test_input_left_as_it_was() -> None:
    """The windows are rings the daemon keeps writing: a refresh must not reorder them."""
    ring = np.array([5.0, 1.0, 4.0, 2.0, 3.0])
    percentiles(ring, (50, 99))
    assert ring.tolist() == [5.0, 1.0, 4.0, 2.0, 3.0]


def test_summary_and_ring_use_them() -> None:
    rng = np.random.default_rng(7)
    late, comp = rng.exponential(2e-4, 1200), rng.exponential(1e-4, 1200)
    stats, ring = DeadlineStats(), Ring(500)
    for a, b in zip(late, comp, strict=True):
        stats.record(float(a), float(b), 0)
        ring.add(float(a))
    s = stats.summary()
    window_late, window_comp = late[-1000:], comp[-1000:]  # what the 1000-tick ring holds
    assert [s.lateness_p50, s.lateness_p99, s.lateness_p999] == \
        [float(x) for x in np.percentile(window_late, [50, 99, 99.9])]
    assert [s.compute_p50, s.compute_p99] == [float(x) for x in
                                              np.percentile(window_comp, [50, 99])]
    assert ring.percentiles(50, 99) == [float(x) for x in np.percentile(late[-500:], [50, 99])]
