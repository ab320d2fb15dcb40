"""The bench signals a daemon on the HIL's own clock (CLOCK_MONOTONIC, from the HIL's
``started`` line), not on the wall clock: the catalogue measures detection from the signal
to the drive-by-wire's reaction, which the HIL stamps on that clock, so a step of the wall
clock, or an error in pairing the two, would move the signal against its reaction (a
reaction stamped before its cause: "no dbw reaction after the fault")."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
import types

import pytest

from cacc.faults import Fault
from cacc_hil import run as bench

START = 0.3  # s, scenario time of the signal
WALL_STEP = -3600.0  # s: the wall clock set back an hour while the bench runs


@pytest.fixture
def child():  # type: ignore[no-untyped-def]
    p = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    yield p
    if p.poll() is None:
        p.kill()
    p.wait()


def _run(popen: subprocess.Popen[bytes], kind: str) -> types.SimpleNamespace:
    fault = Fault(kind=kind, vehicle=1, start=START, duration=0.2)
    return types.SimpleNamespace(
        scenario=types.SimpleNamespace(faults=[fault]), time_scale=1.0, process_faults=[],
        daemon=lambda vehicle: types.SimpleNamespace(popen=popen))


@pytest.mark.parametrize("step", [0.0, WALL_STEP, -WALL_STEP])
def test_a_wall_clock_step_moves_no_process_fault(monkeypatch, child, step):
    real_time = time.time
    stepped = types.SimpleNamespace(monotonic=time.monotonic, sleep=time.sleep,
                                    time=lambda: real_time() + step)
    monkeypatch.setattr(bench, "time", stepped)
    run = _run(child, "sigterm")
    t0 = time.monotonic()
    bench._start_process_faults(run, t0)  # type: ignore[arg-type]
    child.wait(20)  # on the wall clock set back, the signal would wait an hour
    assert child.returncode == -signal.SIGTERM
    assert time.monotonic() - t0 >= START
    [sent] = run.process_faults
    assert sent["kind"] == "sigterm" and sent["vehicle"] == 1
    assert START <= sent["t"] < START + 20  # an hour off, stamped on the stepped wall clock


def test_a_stall_ends_on_the_same_clock(monkeypatch, child):
    real_time = time.time
    monkeypatch.setattr(bench, "time", types.SimpleNamespace(
        monotonic=time.monotonic, sleep=time.sleep, time=lambda: real_time() + WALL_STEP))
    run = _run(child, "sigstop")
    bench._start_process_faults(run, time.monotonic())  # type: ignore[arg-type]
    deadline = time.monotonic() + 20
    while len(run.process_faults) < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    stop, cont = run.process_faults
    assert (stop["kind"], cont["kind"]) == ("sigstop", "sigcont")
    assert stop["t"] >= START and START + 0.2 <= cont["t"] < START + 20
    assert child.poll() is None  # continued, still running
