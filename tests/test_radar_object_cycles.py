"""A list radar's cycles (``cacc.objects.ListAssembler``, the ARS408 class): a header with
the object count and a cycle counter, then the objects. Complete cycles come out whole;
each kind of bad cycle or frame is detected, counted by its code, and never delivered."""

from __future__ import annotations

from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cacc.objects import CycleFault, ListAssembler, RadarObject

MODULO = 65536  # ARS408's 16-bit Obj_MeasCounter
TIMEOUT = 0.5  # s


def obj(i: int) -> RadarObject:
    return RadarObject(i, 10.0 + i, 0.0, 0.0)


def feed(events: list[tuple[Any, ...]]) -> tuple[ListAssembler, list[list[int]]]:
    """("h", count, counter, t) headers and ("o", id) objects; the cycles delivered."""
    a, out = ListAssembler(MODULO, TIMEOUT), []
    for e in events:
        got = a.header(e[1], e[2], e[3]) if e[0] == "h" else a.object(obj(e[1]))
        if got is not None:
            out.append([o.id for o in got])
    return a, out


CASES = [
    # case, frames, cycles delivered, faults counted
    ("two whole cycles", [("h", 2, 7, 0.0), ("o", 1), ("o", 2), ("h", 1, 8, 0.07), ("o", 1)],
     [[1, 2], [1]], {}),
    ("an empty cycle is complete at its header", [("h", 0, 7, 0.0)], [[]], {}),
    ("a missing object frame", [("h", 3, 7, 0.0), ("o", 1), ("o", 2), ("h", 1, 8, 0.07),
                                ("o", 5)], [[5]], {CycleFault.INCOMPLETE: 1}),
    ("a count beyond the frames sent", [("h", 9, 7, 0.0), ("o", 1), ("h", 0, 8, 0.07)],
     [[]], {CycleFault.INCOMPLETE: 1}),
    ("a repeated cycle counter: the cycle and its objects are refused",
     [("h", 1, 7, 0.0), ("o", 1), ("h", 1, 7, 0.07), ("o", 1), ("h", 1, 8, 0.14), ("o", 2)],
     [[1], [2]], {CycleFault.REPEATED: 1}),
    ("a cycle counter behind the newest", [("h", 0, 7, 0.0), ("h", 0, 5, 0.07)], [[]],
     {CycleFault.REORDERED: 1}),
    ("after the timeout any counter starts afresh", [("h", 0, 7, 0.0), ("h", 0, 5, 0.6)],
     [[], []], {}),
    ("an object before any header", [("o", 1), ("h", 1, 7, 0.0), ("o", 1)], [[1]],
     {CycleFault.ORPHAN: 1}),
    ("an object beyond the count", [("h", 1, 7, 0.0), ("o", 1), ("o", 2)], [[1]],
     {CycleFault.OVERFLOW: 1}),
    ("an object ID twice in one cycle", [("h", 2, 7, 0.0), ("o", 1), ("o", 1), ("o", 2)],
     [[1, 2]], {CycleFault.DUPLICATE: 1}),
    ("the counter wraps", [("h", 0, 65535, 0.0), ("h", 0, 0, 0.07)], [[], []], {}),
]


@pytest.mark.parametrize(("frames", "cycles", "faults"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_cycles_and_their_faults(frames: list[tuple[Any, ...]], cycles: list[list[int]],
                                 faults: dict[CycleFault, int]) -> None:
    a, got = feed(frames)
    assert got == cycles
    assert a.faults == faults
    assert a.cycles == len(cycles)


def test_skipped_cycle_counters_are_counted_as_lost_not_refused() -> None:
    a, got = feed([("h", 0, 7, 0.0), ("h", 0, 10, 0.07)])
    assert got == [[], []] and a.lost == 2 and a.faults == {}


cycles = st.lists(st.lists(st.integers(0, 99), max_size=8, unique=True), min_size=1,
                  max_size=12)


@settings(max_examples=200, deadline=None)
@given(cycles, st.data())
def test_whole_cycles_come_out_as_sent_and_a_cut_one_never_does(sent, data) -> None:
    cut = data.draw(st.integers(0, len(sent) - 1))
    drop = sent[cut] and data.draw(st.booleans())
    frames: list[tuple[Any, ...]] = []
    for k, ids in enumerate(sent):
        frames.append(("h", len(ids), k, 0.07 * k))
        frames += [("o", i) for j, i in enumerate(ids) if not (drop and k == cut and j == 0)]
    frames.append(("h", 0, len(sent), 0.07 * len(sent)))  # the next cycle's header
    a, got = feed(frames)
    expected = [ids for k, ids in enumerate(sent) if not (drop and k == cut)] + [[]]
    assert got == expected
    assert a.faults == ({CycleFault.INCOMPLETE: 1} if drop else {})
