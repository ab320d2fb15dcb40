"""The benchmarks' repeats (``bench/headroom.py``'s busy runs, ``bench/scale.py``'s platoon
sizes): a run is made again only when the machine spoiled it (the freeze probe saw a stop,
every missed tick inside one, no overload: ``cacc_hil.platform.retry.machine_spoiled``),
headroom's at most ``--extra-runs`` times in all; an overload or a tick missed outside a
freeze counts."""

from __future__ import annotations

import pytest
from result_records import ScaleRow

from cacc_hil.platform import load, settle
from cacc_hil.platform.settle import Settled

from .benchtools import headroom_run, tool

CALM = Settled(5.0, 1, 0, 0.0, calm=True)


@pytest.fixture
def headroom():
    return tool("headroom")


# a run's judgement as one_run gives it: machine_froze (a platform stall), overloads,
# missed ticks and those of them missed while the probe saw a stop
KINDS = {
    "ok": (False, 0, 0, 0),
    "frozen": (True, 0, 3, 3),  # a platform stall, every missed tick inside it
    "ticks-in-freeze": (False, 0, 4, 4),  # no stall, but ticks missed while a CPU froze
    "overload": (True, 1, 3, 3),  # frozen too, but the bench starved its daemons
    "missed": (True, 0, 3, 2),  # frozen, but a tick missed outside the stop
    "missed-alone": (False, 0, 2, 0),  # ticks missed, no freeze anywhere
}


def run(kind: str):
    """A run labelled by its kind (in its ``bus`` field)."""
    froze, overloads, missed, frozen = KINDS[kind]
    return headroom_run(bus=kind, machine_froze=froze, overloads=overloads,
                        missed_ticks=missed, missed_ticks_frozen=frozen, valid=kind == "ok")


@pytest.mark.parametrize(("script", "count", "extra", "counted", "discarded"), [
    (["ok", "ok", "ok"], 3, 5, ["ok", "ok", "ok"], []),
    (["frozen", "ok", "ok", "ok"], 3, 5, ["ok", "ok", "ok"], ["frozen"]),
    (["ok", "frozen", "frozen", "ok", "ok"], 3, 5, ["ok", "ok", "ok"], ["frozen", "frozen"]),
    # the repeats are a budget over all runs: once spent, a frozen run counts as it is
    (["frozen", "frozen", "ok", "frozen", "ok"], 3, 2, ["ok", "frozen", "ok"],
     ["frozen", "frozen"]),
    # never again for what the bench did: an overload, a tick missed outside a freeze
    (["overload", "ok"], 2, 5, ["overload", "ok"], []),
    (["missed", "ok"], 2, 5, ["missed", "ok"], []),
    (["missed-alone", "ok"], 2, 5, ["missed-alone", "ok"], []),
    (["ticks-in-freeze", "ok"], 1, 5, ["ok"], ["ticks-in-freeze"]),
    (["frozen"], 1, 0, ["frozen"], []),
])
def test_only_the_machine_spoils_a_run(headroom, monkeypatch, tmp_path, script, count,
                                       extra, counted, discarded):
    queue = [run(k) for k in script]
    monkeypatch.setattr(headroom, "one_run", lambda _bus, _out: queue.pop(0))
    waits: list[int] = []
    monkeypatch.setattr(settle, "wait_for_calm",
                        lambda time_scale: waits.append(len(queue)) or CALM)
    got, gone = headroom.busy_runs(count, extra, tmp_path)
    assert [r.bus for r in got] == counted
    assert [r.bus for r in gone] == discarded
    assert not queue  # no run more than the rule asks for
    assert len(waits) == len(discarded)  # calm again before each repeat


@pytest.mark.parametrize(("kind", "again"), [
    ("ok", False), ("frozen", True), ("ticks-in-freeze", True), ("overload", False),
    ("missed", False), ("missed-alone", False),
])
def test_scale_makes_again_what_headroom_does(kind, again):
    """scale.py's row says the same through its own fields: a stall count, and the missed
    ticks by cause. A size whose run also missed ticks for the bench's load is not run
    again, however much the machine froze besides."""
    froze, overloads, missed, frozen = KINDS[kind]
    by_cause = {k: v for k, v in ((load.FROZE, frozen), (load.BENCH, missed - frozen)) if v}
    row = ScaleRow(followers=4, missed_ticks=missed, missed_by_cause=by_cause,
                   hil_longest_skip=0, worst_daemon_late_p99_ms=0.2, hil_late_slots=0,
                   hil_slots=1500, hil_skipped_slots=0, bench_cores=0.5,
                   cpu_percent_of_machine=40.0, bus_load_percent=3.0, left_cacc=False,
                   platform_stalls=int(froze), overloads=overloads, wall_s=15.0)
    assert tool("scale").froze(row) is again
