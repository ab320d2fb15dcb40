"""``cacc bench --attempts N``: a run the machine spoiled (a platform stall, no overload) is
run again, the frozen run's folder kept beside the new one; any other run, or the last one,
is what is reported: a run that froze and also starved its daemons is never run again."""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from cacc_hil.cli_bench import first_valid
from cacc_hil.platform import settle
from cacc_hil.platform.settle import Settled
from cacc_hil.report.tables import Slip, SlipLoad

CALM = Settled(15.0, 3, 2, 0.03, calm=True)

STALL = Slip("sensor frames on vcan1", 19.26, 45.0, True, "machine froze",
             SlipLoad(0.45, None, 0.64, 0.0, 0))


@dataclass
class Verdict:  # what first_valid reads of a BenchReport
    valid: bool
    platform_stalls: list[Slip] = field(default_factory=list)
    machine_spoiled: bool = False


def froze() -> Verdict:
    return Verdict(False, [STALL], machine_spoiled=True)


def froze_and_starved() -> Verdict:  # a stall and an overload in one run
    return Verdict(False, [STALL], machine_spoiled=False)


@pytest.mark.parametrize(("verdicts", "attempts", "runs", "kept"), [
    ([Verdict(True)], 3, 1, []),
    ([froze(), Verdict(True)], 3, 2, [1]),
    ([froze(), froze(), froze()], 3, 3, [1, 2]),  # the last one is reported as it is
    ([froze()], 1, 1, []),
    ([froze_and_starved(), Verdict(True)], 3, 1, []),  # the overload is not excused
    ([froze(), froze_and_starved(), Verdict(True)], 3, 2, [1]),
])
def test_a_frozen_run_is_run_again_and_kept(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                            verdicts: list[Verdict], attempts: int, runs: int,
                                            kept: list[int]):
    out = tmp_path / "bench-paper-5"
    made: list[int] = []
    waits: list[int] = []
    # before each repeat the machine must be calm again: once per kept run
    monkeypatch.setattr(settle, "wait_for_calm", lambda time_scale: waits.append(len(made)) or CALM)

    def run() -> Verdict:
        made.append(len(made) + 1)
        out.mkdir()
        (out / "run.txt").write_text(str(made[-1]))
        return verdicts[len(made) - 1]

    said = io.StringIO()
    report = first_valid(run, out, attempts, said)  # type: ignore[arg-type]
    assert report is verdicts[runs - 1] and len(made) == runs
    assert (out / "run.txt").read_text() == str(runs)
    for k in kept:
        assert (tmp_path / f"bench-paper-5-froze-{k}" / "run.txt").read_text() == str(k)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["bench-paper-5"] + [f"bench-paper-5-froze-{k}" for k in kept])
    assert waits == kept  # after run k was kept, before run k + 1
    lines = said.getvalue().splitlines()
    assert len(lines) == 2 * len(kept)
    assert all("the machine froze during run" in ln and "sensor frames on vcan1 for 45 ms"
               in ln for ln in lines[::2])
    assert all(ln == CALM.text() for ln in lines[1::2])
