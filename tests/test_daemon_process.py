"""caccd as a real process on the cross-process bus: sd_notify, watchdog, SIGTERM."""

from __future__ import annotations

import itertools
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import can
import pytest

from cacc.config import load_config
from cacc.contract import Codec
from cacc.modes import Mode
from cacc_hil.world.script import SensorScript, feed

from .conftest import CONFIG

pytestmark = pytest.mark.processes

WATCHDOG_USEC = 200_000  # pings expected every 100 ms = 10 ticks


def test_notify_watchdog_and_clean_sigterm(tmp_path, bus_server):
    cfg = load_config(CONFIG / "vehicle1.yaml")
    codec = Codec()
    path = str(tmp_path / "notify.sock")
    sd = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sd.bind(path)
    sd.settimeout(0.05)
    env = dict(os.environ, NOTIFY_SOCKET=path, WATCHDOG_USEC=str(WATCHDOG_USEC))
    env.pop("WATCHDOG_PID", None)
    proc = subprocess.Popen(
        [sys.executable, "-m", "caccd.app", "--config", str(CONFIG / "vehicle1.yaml"),
         "--interface", "cacc-relay", "--channel", bus_server],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    sender = can.Bus(interface="cacc-relay", channel=bus_server,
                     can_filters=[{"can_id": 0x7FF, "can_mask": 0x7FF}])  # sends only
    tap = can.Bus(interface="cacc-relay", channel=bus_server)
    notes: list[tuple[float, str]] = []
    frames: list = []
    stop = threading.Event()

    def listen() -> None:
        while not stop.is_set():
            try:
                data = sd.recv(4096)
            except TimeoutError:
                continue
            notes.append((time.monotonic(), data.decode()))

    def record() -> None:
        while not stop.is_set():
            m = tap.recv(0.05)
            if m is not None and codec.name_of(m.arbitration_id) == "ACC_SETPOINT":
                frames.append(codec.decode(m.arbitration_id, m.data).value)

    threads = [threading.Thread(target=listen), threading.Thread(target=record)]
    for t in threads:
        t.start()
    try:
        feed(sender, SensorScript(cfg, codec, spacing=21.0), 4.0, engage_after=2.0)
        t_term = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        rc = proc.wait(5)
        exit_time = time.monotonic() - t_term
        time.sleep(0.3)
    finally:
        stop.set()
        for t in threads:
            t.join()
        if proc.poll() is None:
            proc.kill()
        sender.shutdown()
        tap.shutdown()
        sd.close()
    out = proc.stdout.read() if proc.stdout else ""
    assert rc == 0, out
    assert exit_time < 1.0, exit_time
    texts = [n for _, n in notes]
    assert any("READY=1" in n for n in texts), texts[:5]
    pings = [t for t, n in notes if "WATCHDOG=1" in n]
    assert len(pings) >= 25  # ~4 s at one per 100 ms
    gaps = [b - a for a, b in itertools.pairwise(pings[5:])]
    assert max(gaps) < WATCHDOG_USEC / 1e6  # never let the watchdog expire
    assert any("STOPPING=1" in n for n in texts)
    assert any("mode=CACC" in n for n in texts)
    engaged = [f for f in frames if f.engaged]
    assert engaged, out
    last = frames[-1]
    assert not last.engaged and last.accel_cmd == 0.0 and last.mode == Mode.OFF
    assert "event=mode" in out and "reason=\"driver engage\"" in out


def test_daemon_never_imports_matplotlib():
    code = ("import sys, caccd.app, caccd.service; "
            "assert 'matplotlib' not in sys.modules, 'matplotlib imported'")
    subprocess.run([sys.executable, "-c", code], check=True)
