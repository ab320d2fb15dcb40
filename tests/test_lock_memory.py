"""``realtime.lock_memory``: caccd locks its pages once started (mlockall), so none is evicted
and read back from disk in the middle of a tick; the lock covers what the daemon touched,
not every mapping whole; a refusal is one warning line; the summary counts the page faults
that did read from disk."""

from __future__ import annotations

import errno
import os
import resource
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest

from cacc.config import load_config
from caccd import logs, rt
from caccd.logs import parse

from .conftest import CONFIG

START = 20.0  # s a daemon may take to come up
MAPPED_MIN = 100 << 20  # B: less than the daemon maps (~160 MiB with numpy and cantools)


def status_kib(pid: int) -> dict[str, int]:
    out = {}
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        key, _, value = line.partition(":")
        if key in ("VmLck", "VmRSS"):
            out[key] = int(value.split()[0])
    return out


def realtime_events(text: str, setting: str) -> list[dict[str, str]]:
    return [kv for kv in (parse(ln) for ln in text.splitlines() if "event=realtime" in ln)
            if kv.get("setting") == setting]


@pytest.mark.parametrize("name", ["vehicle1", "vehicle2", "vehicle3", "vehicle4"])
def test_the_shipped_configs_lock_memory(name):
    assert load_config(CONFIG / f"{name}.yaml").lock_memory


@pytest.mark.parametrize(("wanted", "error", "calls", "result"), [
    (False, None, 0, None),  # not asked: not tried, nothing logged
    (True, None, 1, "granted"),
    (True, OSError(errno.EPERM, "Operation not permitted"), 1, "refused"),
    (True, OSError(errno.ENOMEM, "Cannot allocate memory"), 1, "refused"),  # LimitMEMLOCK
])
def test_lock_memory_is_tried_when_asked_and_logged(monkeypatch, capsys, wanted, error,
                                                     calls, result):
    flags: list[int] = []

    def fake(f: int) -> None:
        flags.append(f)
        if error is not None:
            raise error

    monkeypatch.setattr(rt, "_mlockall", fake)
    cfg = replace(load_config(CONFIG / "vehicle1.yaml"), lock_memory=wanted)
    logs.setup("INFO")
    rt.lock_memory(cfg)
    assert len(flags) == calls
    if calls:
        assert flags == [rt.MCL_CURRENT | rt.MCL_FUTURE | rt.MCL_ONFAULT]
    lines = realtime_events(capsys.readouterr().out, "lock_memory")
    assert [kv["result"] for kv in lines] == ([result] if result else [])
    if result == "refused":
        assert "CAP_IPC_LOCK" in lines[0]["hint"] and lines[0]["reason"] == error.strerror


def test_major_faults_counts_reads_from_disk(tmp_path):
    """The counter the summary line carries moves when a page must come from disk."""
    path = tmp_path / "cold.bin"
    path.write_bytes(os.urandom(1 << 20))
    code = (
        "import mmap, os, sys\n"
        "from caccd import rt\n"
        "fd = os.open(sys.argv[1], os.O_RDONLY)\n"
        "os.fsync(fd)\n"
        "os.posix_fadvise(fd, 0, 0, os.POSIX_FADV_DONTNEED)  # out of the page cache\n"
        "m = mmap.mmap(fd, 0, prot=mmap.PROT_READ)\n"
        "before = rt.major_faults()\n"
        "sum(m[i] for i in range(0, len(m), 4096))\n"
        "print(before, rt.major_faults())\n")
    out = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True,
                         text=True, check=True, timeout=30).stdout.split()
    before, after = map(int, out)
    assert after > before


@pytest.mark.processes
def test_the_daemon_locks_what_it_touched(tmp_path, bus_server):
    """A real caccd: granted where it may lock (root, or CAP_IPC_LOCK as the unit gives it),
    its pages locked, and its resident set not blown up to every mapping's size (which
    MCL_CURRENT alone would do: numpy's libraries are read in whole)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "caccd.app", "--config", str(CONFIG / "vehicle1.yaml"),
         "--interface", "cacc-relay", "--channel", bus_server],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert proc.stdout is not None
        lines: list[str] = []
        deadline = time.monotonic() + START
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            lines.append(line)
            if "setting=lock_memory" in line:
                break
        status = status_kib(proc.pid)
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    events = realtime_events("".join(lines), "lock_memory")
    assert len(events) == 1, "".join(lines)
    soft, _hard = resource.getrlimit(resource.RLIMIT_MEMLOCK)
    if os.geteuid() != 0 and soft != resource.RLIM_INFINITY:
        # no CAP_IPC_LOCK (the unit grants it, this test process has none): the limit
        # decides, and the daemon maps far more than a default limit of a few MiB
        if soft >= MAPPED_MIN:
            pytest.skip(f"RLIMIT_MEMLOCK {soft} B may or may not cover the daemon")
        assert events[0]["result"] == "refused" and "CAP_IPC_LOCK" in events[0]["hint"]
        return
    assert events[0]["result"] == "granted"
    assert int(events[0]["major_faults"]) >= 0
    assert status["VmLck"] > 0
    assert status["VmRSS"] < 120 * 1024, status  # ~50 MiB touched; whole mappings: ~160 MiB
