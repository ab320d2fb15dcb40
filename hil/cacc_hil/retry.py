"""Run again only what the machine spoiled: one loop for every bench run that may repeat.

A bench run is repeated when the freeze probe saw a virtual CPU stop during it (the report's
``valid`` is False: a platform stall), never because the bench starved its own daemons, so
each caller passes the judgement it trusts (``valid``) and gets every discarded result back
to show; the benchmarks judge with ``machine_spoiled``. ``cacc bench --attempts``, the fault
catalogue, the vcan stage, the scale benchmark and the end-to-end tests all run through
this loop.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")


def until_valid(attempt: Callable[[int], T], valid: Callable[[T], bool], attempts: int,
                discard: Callable[[int, T], None] | None = None) -> tuple[T, list[T]]:
    """``attempt(0)``, ``attempt(1)``, ... until ``valid`` accepts a result or ``attempts``
    (at least one) were made. Before each further attempt, ``discard(k, result)`` sees the
    one it replaces. Returns the last result, whatever it is, and the discarded ones."""
    runs = max(1, attempts)
    discarded: list[T] = []
    for k in range(runs):
        result = attempt(k)
        if valid(result) or k == runs - 1:
            return result, discarded
        if discard is not None:
            discard(k, result)
        discarded.append(result)
    raise AssertionError("unreachable: at least one attempt")


def machine_spoiled(froze: bool, overloads: int, missed: int, missed_in_freezes: int) -> bool:
    """A run the machine spoiled and nothing else, the one kind of run a benchmark makes
    again: the freeze probe saw a stop (``froze``: a platform stall; or a tick missed inside
    a stop), every tick missed (``missed``) was missed inside a stop, and the bench never
    starved its daemons (no overload). A run with an overload, or with one tick missed
    outside a stop, is the bench's and counts as it is."""
    return ((froze or missed_in_freezes > 0) and not overloads
            and missed == missed_in_freezes)
