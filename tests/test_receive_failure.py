"""A bus that fails on receive (its relay closed the connection, its interface went down)
stops the daemon and the HIL with one line and a code, instead of a reader that raises at
every loop iteration on a descriptor that stays readable: a loop spinning on a core and a
traceback a line, for as long as nobody kills it."""

from __future__ import annotations

import asyncio
import errno
import logging
import signal
import socket
import subprocess
import sys

import can
import pytest

from cacc.config import load_config
from cacc.contract import Codec
from cacc.control import build_controller
from cacc.modes import Code, Mode
from cacc.scenario import load_scenario
from cacc_hil.hil import Hil
from cacc_hil.world.script import SensorScript, feed
from caccd import logs
from caccd.logs import parse
from caccd.loop import LoopShell, drain
from caccd.service import Service

from .conftest import CONFIG

CODEC = Codec()
RUN_LIMIT = 5.0  # s: a run that has not stopped by then has not stopped at all
MAX_READS = 3  # reads of the failed bus: the first, and at most a loop iteration or two


class FailingBus(can.BusABC):
    """A bus whose descriptor is readable for good and whose every read fails, after
    ``good`` reads that find nothing."""

    def __init__(self, error: BaseException, good: int = 0) -> None:
        self._ours, self._theirs = socket.socketpair()
        self._theirs.send(b"x")  # never read: the descriptor stays readable
        self.error = error
        self.good = good
        self.reads = 0
        self.sent: list[can.Message] = []
        super().__init__(channel="failing")
        self.channel_info = "failing test bus"

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        self.reads += 1
        if self.reads <= self.good:
            return None, False
        raise self.error

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self.sent.append(msg)

    def fileno(self) -> int:
        return self._ours.fileno()

    def shutdown(self) -> None:
        super().shutdown()
        self._ours.close()
        self._theirs.close()


ERRORS = [
    can.CanOperationError("the relay closed the connection"),
    OSError(errno.ENETDOWN, "Network is down"),
    ConnectionResetError(errno.ECONNRESET, "Connection reset by peer"),
]


@pytest.mark.parametrize("error", ERRORS, ids=lambda e: type(e).__name__)
@pytest.mark.parametrize("where", ["notifier", "drain"])
def test_the_shell_stops_reading_and_stops(error, where, caplog):
    """Through the Notifier's read (the descriptor is readable) or the wake-up's drain
    (the Notifier has read nothing yet), the owner hears of it once, and the loop stops."""
    bus = FailingBus(error, good=0 if where == "notifier" else 10**9)
    shell = LoopShell()
    heard: list[BaseException] = []
    wakes = [0]

    def on_timer() -> None:
        assert shell.timer is not None
        shell.timer.read()
        wakes[0] += 1
        if where == "drain" and wakes[0] == 3:
            bus.good = 0  # the next read fails
            drain(bus, lambda _m: None, on_error=shell.receive_failed)

    async def run() -> None:
        await asyncio.wait_for(shell.serve(on_timer, [(bus, [lambda _m: None])],
                                           lambda: shell.arm(shell.clock() + 0.01, 0.01),
                                           on_receive_error=heard.append), RUN_LIMIT)

    try:
        with caplog.at_level(logging.ERROR):
            asyncio.run(run())
    finally:
        bus.shutdown()
    assert heard == [error]
    assert shell.receive_error is error
    assert "Exception in callback" not in caplog.text  # asyncio's default handler: unused
    if where == "notifier":
        assert bus.reads <= MAX_READS


def service_on(bus: can.BusABC) -> Service:
    cfg = load_config(CONFIG / "vehicle1.yaml")
    return Service(cfg, build_controller(cfg), bus, CODEC)


@pytest.mark.parametrize("error", ERRORS, ids=lambda e: type(e).__name__)
def test_the_daemon_says_it_once_with_its_code_and_stops(error, capsys):
    bus = FailingBus(error)
    svc = service_on(bus)
    logs.setup("INFO")
    try:
        asyncio.run(asyncio.wait_for(svc.run(), RUN_LIMIT))
    finally:
        bus.shutdown()
    lines = [parse(ln) for ln in capsys.readouterr().out.splitlines()]
    failed = [kv for kv in lines if kv.get("event") == "receive_failed"]
    assert [kv["code"] for kv in failed] == [Code.BUS_RECEIVE_FAILED.value]
    assert failed[0]["channel"] == "failing test bus"
    assert svc.failure is not None and svc.failure.code is Code.BUS_RECEIVE_FAILED
    assert bus.reads <= MAX_READS
    # its last word still went out: disengaged, zero command
    last = [CODEC.decode(m.arbitration_id, m.data).value for m in bus.sent
            if CODEC.name_of(m.arbitration_id) == "ACC_SETPOINT"][-1]
    assert last.mode == int(Mode.OFF) and not last.engaged and last.accel_cmd == 0.0


def test_the_hil_fails_its_run_with_the_code(capsys):
    bus = FailingBus(can.CanOperationError("the relay closed the connection"))
    h = Hil(load_scenario("experiment-2"), [bus])
    try:
        rc = asyncio.run(asyncio.wait_for(h.run(), RUN_LIMIT))
    finally:
        bus.shutdown()
    errors = [parse(ln) for ln in capsys.readouterr().out.splitlines()
              if ln.startswith("event=error")]
    assert rc == 1
    assert [kv["code"] for kv in errors] == [Code.BUS_RECEIVE_FAILED.value]
    assert bus.reads <= MAX_READS


@pytest.mark.processes
def test_caccd_exits_with_one_line_when_its_relay_goes(relay, bus_server):
    """The real part: caccd on the bench's relay, in CACC, and the relay killed. The daemon
    exits 1 with one ``caccd: error:`` line and no traceback (before, it stayed, a core
    busy with a traceback a loop iteration)."""
    proc_relay, _ = relay
    cfg = load_config(CONFIG / "vehicle1.yaml")
    proc = subprocess.Popen(
        [sys.executable, "-m", "caccd.app", "--config", str(CONFIG / "vehicle1.yaml"),
         "--interface", "cacc-relay", "--channel", bus_server],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    sender = can.Bus(interface="cacc-relay", channel=bus_server,
                     can_filters=[{"can_id": 0x7FF, "can_mask": 0x7FF}])
    try:
        feed(sender, SensorScript(cfg, CODEC, spacing=21.0), 3.0, engage_after=1.5)
        proc_relay.send_signal(signal.SIGKILL)
        out, err = proc.communicate(timeout=RUN_LIMIT)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        sender.shutdown()
    assert proc.returncode == 1, err
    assert "Traceback" not in err + out
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("caccd: error: receive failed on "), err
    events = [parse(ln) for ln in out.splitlines()]
    assert [kv["code"] for kv in events if kv.get("event") == "receive_failed"] == [
        Code.BUS_RECEIVE_FAILED.value]
    modes = [kv["mode"] for kv in events if kv.get("event") == "mode"]
    assert "CACC" in modes  # it was engaged when the bus went
