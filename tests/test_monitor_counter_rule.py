"""The monitor counts a message's repeated, reordered and lost frames by the contract's own
sequence rule (``cacc.contract.check_counter``), whatever its shortcut for the next counter:
over random counter sequences and gaps, its counts equal the rule's applied frame by frame."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from cacc.contract import check_counter
from cacc.platoon_view import COUNTER_TIMEOUT, FrameCounts, _in_sequence

MODULO = 15  # the contract's alive counter: 0..14


def by_the_rule(frames: list[tuple[int, float]]) -> tuple[int, int, int, int]:
    """(accepted, repeated, reordered, lost), check_counter applied to each frame."""
    newest: int | None = None
    last = -1e9
    accepted = repeated = reordered = lost = 0
    for counter, t in frames:
        if newest is not None:
            seq = check_counter(counter, newest, MODULO, t - last <= COUNTER_TIMEOUT)
            repeated += seq.stale == "repeated"
            reordered += seq.stale == "reordered"
            if seq.stale is not None:
                continue
            lost += seq.lost
        newest, last, accepted = counter, t, accepted + 1
    return accepted, repeated, reordered, lost


@given(st.lists(st.tuples(st.integers(0, MODULO - 1), st.sampled_from([0.01, 0.3, 0.8])),
                max_size=60))
def test_the_monitor_counts_as_the_contract_rule(steps: list[tuple[int, float]]):
    frames, t = [], 0.0
    for counter, dt in steps:
        t += dt
        frames.append((counter, t))
    counts = FrameCounts()
    accepted = 0
    for counter, at in frames:
        if _in_sequence(counts, counter, at, MODULO):
            counts.last = at
            accepted += 1
    assert (accepted, counts.repeated, counts.reordered, counts.lost) == by_the_rule(frames)
