"""The bench raises its processes to SCHED_FIFO, helper threads included: a thread left
under the default scheduler shares the GIL with the raised main thread, and a busy program
beside the bench could hold it off its CPU while it holds the GIL (the relay's recording
writer, whose main thread forwards every frame of the bench)."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest

from cacc_hil.run import BENCH_FIFO, raise_priority

pytestmark = pytest.mark.processes

CHILD = """
import sys, threading, time
threading.Thread(target=time.sleep, args=(30,), daemon=True, name="helper").start()
print("ready", flush=True)
sys.stdin.read()
"""


def _policy(tid: int) -> tuple[int, int]:
    return os.sched_getscheduler(tid), os.sched_getparam(tid).sched_priority


def test_the_main_thread_and_its_helpers_are_raised():
    proc = subprocess.Popen([sys.executable, "-c", CHILD], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
        if not raise_priority(proc.pid):
            pytest.skip("SCHED_FIFO not permitted here (needs root or CAP_SYS_NICE)")
        tids = sorted(int(t) for t in os.listdir(f"/proc/{proc.pid}/task"))
        got = {tid: _policy(tid) for tid in tids}
    finally:
        assert proc.stdin is not None
        proc.stdin.close()
        proc.wait(5)
    assert len(tids) == 2
    helper = next(t for t in tids if t != proc.pid)
    assert got == {proc.pid: (os.SCHED_FIFO, BENCH_FIFO),
                   helper: (os.SCHED_FIFO, BENCH_FIFO - 1)}


def test_a_process_that_is_gone_is_not_raised():
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait(5)
    time.sleep(0.05)
    assert raise_priority(proc.pid) is False
