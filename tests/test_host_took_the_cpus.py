"""A slip while the host stole more CPU time than the bench used, of CPUs the bench left
idle, is the host's (a platform stall: the run is made again), even where no freeze probe
saw a whole stop; a bench that kept the CPUs busy still fails as an overload, stolen time
or not.

The first row is a window recorded in a bad spell of this host (fresh-clone CI,
2026-12-20): an HIL slot 62.3 ms late, the machine 11 % busy, the bench at 0.14 cores, PSI
pressure 0.20, 25 % of the CPUs stolen, and no probe gap.
"""

from __future__ import annotations

import io
from dataclasses import dataclass

import pytest

from cacc_hil.cli_bench import first_valid
from cacc_hil.platform import load, settle
from cacc_hil.report.forensics import hiccups, platform_stalls
from cacc_hil.report.render import stall_line
from cacc_hil.report.tables import Slip

from .test_platform_stalls import LATE_HIL, T0, daemon, run_with


def window_of(busy: float, steal: float, bench: float, pressure: float | None = None,
              at: tuple[float, float] = (4.5, 5.2)) -> list[load.MachineSample]:
    """Samples every 50 ms: 5 % busy, no steal and the bench at 0.2 cores, but within
    scenario times ``at``: ``busy`` and ``steal`` of all CPUs, ``bench`` cores."""
    out, idle, stolen, waited, mine, t = [], 0.0, 0.0, 0.0, 0.0, -1.0
    while t < 11.0:
        inside = at[0] <= t <= at[1]
        idle += 0.05 * load.CPUS * (1.0 - (busy if inside else 0.05))
        stolen += 0.05 * load.CPUS * (steal if inside else 0.0)
        waited += 0.05 * ((pressure or 0.0) if inside else 0.0)
        mine += 0.05 * (bench if inside else 0.2)
        out.append(load.MachineSample(T0 + t, idle, stolen, None if pressure is None else waited,
                               {"hil": mine}))
        t += 0.05
    return out


CASES = [  # (busy, steal, bench cores, pressure, probe gaps, cause)
    (0.11, 0.25, 0.14, 0.20, [], load.STOLEN),  # the recorded window
    (0.60, 0.30, 0.40, None, [], load.STOLEN),  # busy counts steal: 0.3 of the CPUs ours
    (0.11, 0.05, 0.14, 0.20, [], load.BENCH),  # a twentieth stolen: the bench's own slip
    (0.40, 0.25, 0.60, None, [], load.BENCH),  # the bench used more than the host took
    (0.80, 0.25, 1.20, 0.50, [], load.BENCH),  # a busy bench, stolen time or not
    (0.80, 0.15, 0.30, 0.40, [], load.OTHER),  # a busy neighbour: not the host's
    (0.11, 0.25, 0.14, 0.20, [(T0 + 4.84, T0 + 4.88)], load.FROZE),  # the probe stopped
]


@pytest.mark.parametrize(("busy", "steal", "bench", "pressure", "gaps", "cause"), CASES)
def test_the_cause_of_a_slip_beside_stolen_time(busy, steal, bench, pressure, gaps, cause):
    samples = window_of(busy, steal, bench, pressure)
    got, w = load.cause(samples, T0 + 4.85, gaps)
    assert got == cause
    assert w is not None and w.steal == pytest.approx(steal, abs=0.01)


@pytest.mark.parametrize(("steal", "bench", "stall"), [(0.25, 0.14, True), (0.25, 0.6, False)])
def test_a_slip_the_host_took_is_a_platform_stall_not_an_overload(tmp_path, steal, bench,
                                                                   stall):
    run = run_with(tmp_path, {4.85: 0.033}, [LATE_HIL], window_of(0.11, steal, bench, 0.2))
    run.freezes = []  # the probe ran under SCHED_FIFO and saw no stop
    d = daemon("radar timeout (55 ms)", 4.95)
    severe = [h for h in hiccups(run, d) if h.severe]
    assert severe
    assert bool(platform_stalls(run, d)) is stall
    assert {h.cause for h in severe} == {load.STOLEN if stall else load.BENCH}


@dataclass
class Verdict:  # what first_valid reads of a BenchReport
    platform_stalls: list[Slip]
    machine_spoiled: bool = True


def test_the_summary_and_a_repeat_name_the_host(tmp_path, monkeypatch):
    run = run_with(tmp_path, {4.85: 0.033}, [LATE_HIL], window_of(0.11, 0.25, 0.14, 0.2))
    run.freezes = []
    stalls = platform_stalls(run, daemon("radar timeout (55 ms)", 4.95))
    assert stall_line(stalls[0]).startswith(
        "PLATFORM STALL (host took the CPUs): caccd vcan1: radar timeout (55 ms) during a "
        "slip at t = 4.95 s (CPUs 11% busy, 25% stolen by the host, bench 0.14 cores); the "
        "daemons saw a real input loss")
    monkeypatch.setattr(settle, "wait_for_calm",
                        lambda time_scale: settle.Settled(15.0, 3, 2, 0.03, calm=True))
    out, said = tmp_path / "bench", io.StringIO()
    verdicts = iter([Verdict(stalls), Verdict([], machine_spoiled=False)])

    def again() -> Verdict:
        out.mkdir()
        return next(verdicts)

    first_valid(again, out, 2, said)  # type: ignore[arg-type]
    line = said.getvalue().splitlines()[0]
    assert line.startswith("the host took the CPUs during run 1 (caccd vcan1: radar timeout")
    assert "; it stole more CPU time than the bench used): it is kept in" in line
