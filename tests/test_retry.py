"""The one re-run loop: what is run, what is kept, what is given back."""

from __future__ import annotations

import pytest

from cacc_hil.platform.retry import until_valid


@pytest.mark.parametrize(("verdicts", "attempts", "runs", "last_valid"), [
    ([True], 3, 1, True),
    ([False, True], 3, 2, True),
    ([False, False, True], 3, 3, True),
    ([False, False, False], 3, 3, False),  # the last one is returned, invalid as it is
    ([False, True], 1, 1, False),  # one attempt: never run again
    ([False, True], 0, 1, False),  # fewer than one: one all the same
])
def test_runs_until_valid_or_out_of_attempts(verdicts, attempts, runs, last_valid):
    made: list[int] = []
    seen: list[tuple[int, tuple[int, bool]]] = []

    def attempt(k: int) -> tuple[int, bool]:
        made.append(k)
        return k, verdicts[k]

    last, discarded = until_valid(attempt, lambda r: r[1], attempts,
                                  lambda k, r: seen.append((k, r)))
    assert made == list(range(runs))
    assert last == (runs - 1, last_valid)
    assert discarded == [(k, False) for k in range(runs - 1)]
    assert seen == list(enumerate(discarded))  # each discarded one seen before the next run


@pytest.mark.parametrize(("verdicts", "attempts", "order"), [
    ([True], 3, ["run 0"]),  # valid at once: nothing to settle
    ([False, True], 3, ["run 0", "discard 0", "settle", "run 1"]),
    ([False, False], 2, ["run 0", "discard 0", "settle", "run 1"]),  # not after the last
])
def test_settle_runs_between_a_discard_and_the_repeat(verdicts, attempts, order):
    events: list[str] = []

    def attempt(k: int) -> bool:
        events.append(f"run {k}")
        return verdicts[k]

    until_valid(attempt, lambda r: r, attempts, lambda k, _r: events.append(f"discard {k}"),
                lambda: events.append("settle"))
    assert events == order
