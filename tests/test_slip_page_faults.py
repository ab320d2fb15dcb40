"""The load monitor counts each bench process's page faults that read from disk, and a
slip's line says how many fell around it: a process waiting for the disk misses its frame
however idle the CPUs are."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest

from cacc_hil.platform import load
from cacc_hil.report.render import _faults_text, slip_text
from cacc_hil.report.tables import Slip, SlipLoad


def sample(wall: float, faults: dict[str, int]) -> load.MachineSample:
    return load.MachineSample(wall, idle=wall * load.CPUS, steal=0.0, waiting=None,
                       procs={n: 0.0 for n in faults}, faults=faults)


@pytest.mark.parametrize(("a", "b", "window_faults", "by_process"), [
    ({"hil": 3, "caccd vcan1": 7}, {"hil": 3, "caccd vcan1": 7}, 0, {}),
    ({"hil": 3, "caccd vcan1": 7}, {"hil": 5, "caccd vcan1": 8}, 3,
     {"hil": 2, "caccd vcan1": 1}),
    ({"hil": 3}, {"hil": 3, "relay": 4}, 0, {"relay": 4}),  # started in between
])
def test_faults_between_two_samples(a, b, window_faults, by_process):
    samples = [sample(0.0, a), sample(1.0, b)]
    w = load.window(samples, 0.0, 1.0)
    assert w is not None and w.faults == window_faults
    assert load.major_faults(samples, 0.0, 1.0) == by_process


@pytest.mark.parametrize(("ld", "shown", "absent"), [
    (SlipLoad(0.27, None, 0.39, 0.0, 4),
     "(CPUs 27% busy, bench 0.39 cores, 4 page faults read from disk)", None),
    (SlipLoad(0.27, None, 0.39, 0.0, 0), "(CPUs 27% busy, bench 0.39 cores)", "page faults"),
])
def test_the_slip_line_shows_page_faults_when_there_were_any(ld, shown, absent):
    text = slip_text(Slip("sensor frames on vcan2", 7.51, 39.0, True, "bench overload", ld))
    assert shown in text
    if absent:
        assert absent not in text


def test_the_cpu_line_names_the_processes_that_faulted():
    assert _faults_text({}) == ""
    assert _faults_text({"hil": 2, "caccd vcan3": 1}) == (
        "; 3 page faults read from disk (hil 2, caccd vcan3 1)")


COLD_READ = """
import mmap, os, sys, time
fd = os.open(sys.argv[1], os.O_RDONLY)
os.posix_fadvise(fd, 0, 0, os.POSIX_FADV_DONTNEED)
m = mmap.mmap(fd, 0, prot=mmap.PROT_READ)
sys.stdin.readline()  # sampled before this
sum(m[i] for i in range(0, len(m), 4096))
print("read", flush=True)
time.sleep(0.5)  # sampled after
"""


def test_the_monitor_samples_a_process_reading_from_disk(tmp_path):
    path = tmp_path / "cold.bin"
    with open(path, "wb") as f:
        f.write(os.urandom(1 << 20))
        f.flush()
        os.fsync(f.fileno())
    child = subprocess.Popen([sys.executable, "-c", COLD_READ, str(path)],
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    mon = load.LoadMonitor(period=0.02)
    try:
        mon.watch("reader", child.pid)
        mon.start()
        time.sleep(0.3)
        t0 = time.time()
        time.sleep(0.1)  # the sample nearest t0 comes before the read
        assert child.stdin is not None and child.stdout is not None
        child.stdin.write("go\n")
        child.stdin.flush()
        assert child.stdout.readline() == "read\n"
        time.sleep(0.2)
        t1 = time.time()
    finally:
        samples = mon.stop()
        child.wait(5)
    assert load.major_faults(samples, t0, t1).get("reader", 0) >= 1
    w = load.window(samples, t0, t1)
    assert w is not None and w.faults >= 1
