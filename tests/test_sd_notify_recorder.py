"""The bench's stand-in for systemd's side of sd_notify stamps each datagram when it
arrives, in a process of its own: a test process that holds its interpreter (a neighbouring
run's report and plot) delays no stamp, so a watchdog gap in the record is one the daemon
made. Each daemon's datagrams land in its own record, and one sent just before the
recorder stops is kept."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cacc.errors import BenchError
from cacc_hil.notify import NotifyRecorder

pytestmark = pytest.mark.processes

SENDER = """
import socket, sys, time
address, n, period = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
for _ in range(n):
    s.sendto(f"WATCHDOG=1\\nX_SENT={time.monotonic()!r}".encode(), "\\0" + address[1:])
    time.sleep(period)
"""
PINGS = 12
PERIOD = 0.1  # s between the sender's pings
HOLD = 1.5  # s the test process keeps its interpreter to itself
LATE = 0.5  # s: a stamp this far after its send was made by a recorder that waited


def send(address: str, *fields: str) -> None:
    with socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM) as s:
        s.sendto("\n".join(fields).encode(), "\0" + address[1:])


def hold_the_interpreter(seconds: float) -> None:
    """Run Python bytecode with no thread switch allowed for ``seconds``."""
    interval = sys.getswitchinterval()
    sys.setswitchinterval(seconds * 4)
    try:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            pass
    finally:
        sys.setswitchinterval(interval)


@pytest.fixture
def recorder(tmp_path: Path):
    rec = NotifyRecorder(["vcan1", "vcan2"], tmp_path / "sd_notify.jsonl", dict(os.environ))
    yield rec
    rec.close()


def test_stamps_are_made_while_the_bench_holds_its_interpreter(recorder: NotifyRecorder
                                                               ) -> None:
    sender = subprocess.Popen([sys.executable, "-c", SENDER, recorder.addresses[0],
                               str(PINGS), str(PERIOD)])
    try:
        hold_the_interpreter(HOLD)
        assert sender.wait(30) == 0
    finally:
        sender.kill()
        sender.wait()
    recorder.close()
    got = recorder.messages[0]
    assert len(got) == PINGS
    late = [round(t - float(m.split("X_SENT=")[1]), 3) for t, m in got]
    assert max(late) < LATE, late
    assert recorder.daemon(0).summary().watchdog_pings == PINGS


@pytest.mark.parametrize("fields, daemon, ready, stopping", [
    (("READY=1", "STATUS=mode=STANDBY"), 0, True, False),
    (("STATUS=mode=OFF",), 1, False, False),
    (("STOPPING=1",), 1, False, True),
])
def test_each_daemon_has_its_own_record(recorder: NotifyRecorder, fields: tuple[str, ...],
                                        daemon: int, ready: bool, stopping: bool) -> None:
    send(recorder.addresses[daemon], *fields)
    recorder.close()  # sent just before the stop, as a daemon's last STOPPING=1 is
    mine, other = recorder.daemon(daemon), recorder.daemon(1 - daemon)
    assert (mine.ready(), mine.summary().stopping) == (ready, stopping)
    assert recorder.messages[1 - daemon] == []
    assert not other.ready()
    if ready:
        first = mine.first("READY=1")
        assert first is not None and first <= time.monotonic()


def test_a_recorder_that_cannot_bind_is_one_bench_error(
        tmp_path: Path, recorder: NotifyRecorder, capfd: pytest.CaptureFixture[str]) -> None:
    taken = recorder.addresses[:1]
    with pytest.raises(BenchError, match="sd_notify recorder did not start"):
        NotifyRecorder(["x"], tmp_path / "other.jsonl", dict(os.environ), addresses=taken)
    err = capfd.readouterr().err
    assert f"cannot bind {taken[0]}" in err and "Address already in use" in err
    assert "Traceback" not in err
