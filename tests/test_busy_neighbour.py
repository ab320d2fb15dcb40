"""The busy neighbour of the beside-load test: one process spinning beside the bench, its
own only when none spins there already, and gone after."""

from __future__ import annotations

import pytest

from cacc_hil.platform import load

from .benchruns import NEIGHBOUR_SECONDS, NEIGHBOUR_SHARE, busy_neighbour

pytestmark = pytest.mark.processes


@pytest.mark.parametrize(("share", "starts"), [
    (0.0, True),  # an idle machine: the test brings its own
    (NEIGHBOUR_SHARE - 0.01, True),
    (NEIGHBOUR_SHARE, False),  # one spins already (the suite run beside a busy process)
    (1.0, False),
])
def test_starts_a_process_only_when_none_spins(share, starts):
    asked = []

    def measured(seconds: float) -> float:
        asked.append(seconds)
        return share

    with busy_neighbour(measured) as p:
        assert (p is not None) == starts
        if p is not None:
            assert p.poll() is None  # still spinning
    assert asked == [NEIGHBOUR_SECONDS]
    if p is not None:
        assert p.returncode is not None  # killed and waited for on the way out


def test_the_process_it_starts_counts_as_a_neighbour():
    """What it starts is what it would take for one: a second look finds it spinning."""
    with busy_neighbour(lambda _s: 0.0) as p:
        assert p is not None
        assert load.own_busy_share(NEIGHBOUR_SECONDS) >= NEIGHBOUR_SHARE
