"""Run again only what the machine spoiled: one loop for every bench run that may repeat.

A bench run is repeated when the machine stalled during it (a platform stall: the freeze
probe saw a virtual CPU stop, or the host took the CPUs, ``load.PLATFORM``) and nothing the
judge of the run counts happened besides: never because the bench starved its own
daemons, or a clean repeat would excuse the starving. Each caller passes that judgement and
gets every discarded result back to show. Runs judged by the acceptance checks (``cacc
bench --attempts``, the fault catalogue, the vcan stage, the end-to-end tests) read the
report's ``machine_spoiled`` (``run_spoiled``); the benchmarks, which count every missed
tick, ``machine_spoiled`` here.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")


def until_valid(attempt: Callable[[int], T], valid: Callable[[T], bool], attempts: int,
                discard: Callable[[int, T], None] | None = None,
                settle: Callable[[], object] | None = None) -> tuple[T, list[T]]:
    """``attempt(0)``, ``attempt(1)``, ... until ``valid`` accepts a result or ``attempts``
    (at least one) were made. Before each further attempt, ``discard(k, result)`` sees the
    one it replaces, then ``settle()`` runs (``settle.wait_for_calm``: the repeat does not
    start inside the bad spell that spoiled the run). Returns the last result, whatever it
    is, and the discarded ones."""
    runs = max(1, attempts)
    discarded: list[T] = []
    for k in range(runs):
        result = attempt(k)
        if valid(result) or k == runs - 1:
            return result, discarded
        if discard is not None:
            discard(k, result)
        discarded.append(result)
        if settle is not None:
            settle()
    raise AssertionError("unreachable: at least one attempt")


def run_spoiled(platform_stalls: int, overloads: int) -> bool:
    """A run the machine spoiled and nothing else, as the acceptance checks judge one: a
    platform stall (a severe slip while the machine ran nothing) and no overload (a severe
    slip while the CPUs were busy, which ``acceptance.overloads`` fails). Single missed
    ticks are left out: the checks do not fail them, and a fault may miss ticks on purpose
    (the catalogue's daemon stall misses 19)."""
    return platform_stalls > 0 and overloads == 0


def machine_spoiled(froze: bool, overloads: int, missed: int, missed_in_freezes: int) -> bool:
    """A run the machine spoiled and nothing else, the one kind of run a benchmark makes
    again: the freeze probe saw a stop (``froze``: a platform stall; or a tick missed inside
    a stop), every tick missed (``missed``) was missed inside a stop, and the bench never
    starved its daemons (no overload). A run with an overload, or with one tick missed
    outside a stop, is the bench's and counts as it is. It is ``run_spoiled`` with the
    missed ticks judged too, as the benchmarks judge them."""
    stopped = froze or missed_in_freezes > 0
    return run_spoiled(int(stopped), overloads) and missed == missed_in_freezes
