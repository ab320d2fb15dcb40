"""Before a spoiled run is made again, the bench waits until the freeze probe watches a
whole window without a stop (``cacc_hil.platform.settle``), at most LIMIT; without SCHED_FIFO the
probe proves nothing and nothing is waited for."""

from __future__ import annotations

import io
import os

import pytest

from cacc_hil.platform import load, settle
from cacc_hil.platform.settle import Settled, wait_for_calm


class ScriptedProbe:
    """One window of the probe: the stops it saw (durations in s), SCHED_FIFO or not."""

    def __init__(self, stops: list[float], fifo: bool = True) -> None:
        self.fifo = fifo
        self.gaps = [(0.0, d) for d in stops]

    def start(self) -> ScriptedProbe:
        return self

    def stop(self) -> None:
        pass


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def sleep(self, s: float) -> None:
        self.now += s

    def __call__(self) -> float:
        return self.now


@pytest.mark.parametrize(("windows", "limit", "expected"), [
    ([[]], 90.0, Settled(5.0, 1, 0, 0.0, calm=True)),  # calm at once: one window
    ([[0.012], [0.03, 0.009], []], 90.0, Settled(15.0, 3, 2, 0.03, calm=True)),
    ([[0.012]] * 30, 20.0, Settled(20.0, 4, 4, 0.012, calm=False)),  # stormy: the limit
    ([[0.05]], 90.0, Settled(5.0, 0, 0, 0.0, calm=False, fifo=False)),  # no SCHED_FIFO
])
def test_waits_for_a_window_without_a_stop(windows, limit, expected):
    clock = Clock()
    fifo = expected.fifo
    probes = iter([ScriptedProbe(w, fifo) for w in windows])
    got = wait_for_calm(calm=5.0, limit=limit, probe=lambda: next(probes),
                        sleep=clock.sleep, clock=clock, steal=lambda: 0.0)
    assert got == expected


class Steal:
    """The host's stolen CPU s, growing by ``shares[k]`` of all CPUs in window k."""

    def __init__(self, clock: Clock, shares: list[float]) -> None:
        self.clock, self.shares, self.total, self.reads = clock, shares, 0.0, 0

    def __call__(self) -> float:
        if self.reads % 2:  # the read after a window's sleep
            self.total += self.shares[self.reads // 2] * 5.0 * load.CPUS
        self.reads += 1
        return self.total


@pytest.mark.parametrize(("shares", "limit", "expected"), [
    ([0.05], 90.0, Settled(5.0, 1, 0, 0.0, calm=True)),  # a little steal is calm
    ([0.25, 0.3, 0.02], 90.0, Settled(15.0, 3, 0, 0.0, calm=True, stolen=2, most_stolen=0.3)),
    ([0.2] * 30, 10.0, Settled(10.0, 2, 0, 0.0, calm=False, stolen=2, most_stolen=0.2)),
])
def test_a_window_the_host_stole_from_is_not_calm(shares, limit, expected):
    clock = Clock()
    probes = iter([ScriptedProbe([]) for _ in shares])
    got = wait_for_calm(calm=5.0, limit=limit, probe=lambda: next(probes),
                        sleep=clock.sleep, clock=clock, steal=Steal(clock, shares))
    assert got == expected


@pytest.mark.parametrize(("s", "text"), [
    (Settled(15.0, 3, 2, 0.03, calm=True),
     "waited 15 s for the machine to be calm (2 of 3 windows of the freeze probe saw a "
     "stop, the longest 30 ms)"),
    (Settled(90.0, 18, 18, 0.061, calm=False),
     "the machine was not calm after 90 s (18 of 18 windows of the freeze probe saw a stop, "
     "the longest 61 ms); running anyway"),
    (Settled(15.0, 3, 0, 0.0, calm=True, stolen=2, most_stolen=0.3),
     "waited 15 s for the machine to be calm (0 of 3 windows of the freeze probe saw a "
     "stop, the longest 0 ms; in 2 the host stole 10% of the CPUs or more, at most 30%)"),
    (Settled(0.2, 0, 0, 0.0, calm=False, fifo=False),
     "not waited for calm: the freeze probe could not run under SCHED_FIFO"),
])
def test_says_what_it_waited_for(s, text):
    assert s.text() == text


def test_the_real_probe_watches_a_window():
    got = wait_for_calm(calm=0.3, limit=0.0)
    if not got.fifo:  # refused SCHED_FIFO: only where this process may not have it
        assert os.geteuid() != 0
        assert got.windows == 0 and got.text().startswith("not waited for calm")
        return
    assert got.windows == 1 and got.waited >= 0.3
    assert got.calm == (got.stopped == 0 and got.stolen == 0)


@pytest.mark.parametrize(("say", "time_scale", "prefix"), [
    (True, 1.0, ""),
    (True, 20.0, "paper-5: a platform stall; "),  # the catalogue's scale reaches the probe
    (False, 1.0, ""),  # nowhere to say it: waits all the same
])
def test_before_repeat_waits_and_says_so(monkeypatch, say, time_scale, prefix):
    calls: list[float] = []
    done = Settled(15.0, 3, 2, 0.03, calm=True)
    monkeypatch.setattr(settle, "wait_for_calm",
                        lambda time_scale: calls.append(time_scale) or done)
    out = io.StringIO()
    wait = settle.before_repeat(out if say else None, time_scale, prefix)
    assert calls == []  # nothing before the repeat is due
    wait()
    assert calls == [time_scale]
    assert out.getvalue() == (f"{prefix}{done.text()}\n" if say else "")

