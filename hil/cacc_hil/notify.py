"""systemd's side of sd_notify for a bench run's daemons, in a process of its own.

systemd stamps a daemon's datagrams in its own event loop, so a watchdog gap it sees is one
the daemon made. A thread in the bench's process would stamp them only once it held the
interpreter, and the bench's own work (a report and its plot, built beside another run)
held it for up to a second: a gap no daemon made. So one ``python -m cacc_hil.notify`` per
run binds a datagram socket per daemon (abstract namespace, as ``NOTIFY_SOCKET=@name``
allows: no file, so any output folder works, a 9p-shared one included) and appends each
datagram with its CLOCK_MONOTONIC arrival to a file, one JSON line each
(``[t, daemon index, text]``); the bench reads that file.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import selectors
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from cacc.errors import BenchError

WATCHDOG_USEC = 1_000_000  # as systemd/caccd@.service's WatchdogSec=1s
BOUND = "bound"  # the line the process prints once every socket is bound
STOP_TIMEOUT = 5.0  # s for it to write what is left and exit after SIGTERM
_NUMBERS = itertools.count()  # benches may run side by side in one process


@dataclass(frozen=True)
class NotifySummary:
    """A daemon's sd_notify messages as systemd would see them."""
    ready: bool
    watchdog_pings: int
    max_ping_gap_s: float | None  # wall s; None: fewer than two pings
    watchdog_sec: float  # WatchdogSec= the bench gives it, at the run's time scale
    stopping: bool


class NotifyRecorder:
    """The recording process of one run, and what it wrote so far, daemon by daemon."""

    def __init__(self, names: Sequence[str], path: Path, env: dict[str, str],
                 addresses: Sequence[str] | None = None) -> None:
        # default: names no other bench, in this process or another, has taken
        self.addresses = list(addresses or [f"@cacc-bench-{os.getpid()}-{next(_NUMBERS)}-{n}"
                                            for n in names])
        self.path = path
        self.messages: list[list[tuple[float, str]]] = [[] for _ in self.addresses]
        self._offset = 0
        self.popen = subprocess.Popen(
            [sys.executable, "-m", "cacc_hil.notify", "--out", str(path), *self.addresses],
            stdout=subprocess.PIPE, text=True, env=env)
        assert self.popen.stdout is not None  # it writes nothing after BOUND (cf. FreezeProbe)
        if self.popen.stdout.readline().strip() != BOUND:  # it exited, its one line on stderr
            self.close()
            raise BenchError("the bench's sd_notify recorder did not start (its error is "
                             "above); is another bench using the same socket names?")

    def daemon(self, i: int) -> DaemonNotify:
        return DaemonNotify(self, i)

    def poll(self) -> None:
        """Take the lines written since the last look (a line not yet ended waits)."""
        try:
            with open(self.path, "rb") as fh:
                fh.seek(self._offset)
                data = fh.read()
        except FileNotFoundError:
            return
        complete = data[:data.rfind(b"\n") + 1]
        self._offset += len(complete)
        for line in complete.splitlines():
            t, i, text = json.loads(line)
            self.messages[i].append((t, text))

    def close(self) -> None:
        """Stop the process (it writes what is still in its sockets first) and read all."""
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGTERM)
            try:
                self.popen.wait(STOP_TIMEOUT)
            except subprocess.TimeoutExpired:
                self.popen.kill()
                self.popen.wait()
        if self.popen.stdout is not None:
            self.popen.stdout.close()
        self.poll()


@dataclass(frozen=True)
class DaemonNotify:
    """One daemon's sd_notify socket and what arrived on it when."""
    recorder: NotifyRecorder
    index: int

    @property
    def address(self) -> str:
        return self.recorder.addresses[self.index]

    def _messages(self) -> list[tuple[float, str]]:
        self.recorder.poll()
        return self.recorder.messages[self.index]

    def ready(self) -> bool:
        return self.first("READY=1") is not None

    def first(self, field_: str) -> float | None:
        """time.monotonic() at which ``field_`` (e.g. READY=1) first came; None: never."""
        return next(iter(_times(self._messages(), field_)), None)

    def summary(self, time_scale: float = 1.0) -> NotifySummary:
        """READY, the largest gap between watchdog pings (wall s) and STOPPING."""
        got = self._messages()
        pings = _times(got, "WATCHDOG=1")
        gaps = [b - a for a, b in itertools.pairwise(pings)]
        return NotifySummary(bool(_times(got, "READY=1")), len(pings),
                             round(max(gaps), 3) if gaps else None,
                             WATCHDOG_USEC / 1e6 * time_scale, bool(_times(got, "STOPPING=1")))


def _times(messages: list[tuple[float, str]], field_: str) -> list[float]:
    """When each datagram holding ``field_`` (one of its lines) came."""
    return [t for t, m in messages if field_ in m.split("\n")]


def _bind(addresses: Sequence[str]) -> list[socket.socket]:
    socks = []
    for a in addresses:
        s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        s.bind("\0" + a.removeprefix("@"))
        s.setblocking(False)
        socks.append(s)
    return socks


def _drain(sock: socket.socket, i: int, out: IO[str]) -> None:
    """Write every datagram waiting on ``sock``, stamped now."""
    while True:
        try:
            data = sock.recv(4096)
        except BlockingIOError:
            return
        out.write(json.dumps([time.monotonic(), i, data.decode(errors="replace")]) + "\n")
        out.flush()


def record(addresses: Sequence[str], out: IO[str], bound: IO[str]) -> None:
    """Bind, say so on ``bound``, then write each datagram as it comes until SIGTERM."""
    socks = _bind(addresses)
    wake_r, wake_w = socket.socketpair()
    wake_r.setblocking(False)
    wake_w.setblocking(False)
    # SIGTERM only wakes the loop: a handler that raised could come between a datagram's
    # recv and its line, and lose it
    signal.set_wakeup_fd(wake_w.fileno())
    signal.signal(signal.SIGTERM, lambda signum, frame: None)
    sel = selectors.DefaultSelector()
    for i, s in enumerate(socks):
        sel.register(s, selectors.EVENT_READ, (s, i))
    sel.register(wake_r, selectors.EVENT_READ, None)
    print(BOUND, file=bound, flush=True)
    try:
        while not _wait_and_write(sel, out):
            pass
        # a STOPPING=1 sent just before its daemon exited is still in the socket
        for i, s in enumerate(socks):
            _drain(s, i, out)
    finally:
        signal.set_wakeup_fd(-1)
        sel.close()
        for s in [*socks, wake_r, wake_w]:
            s.close()


def _wait_and_write(sel: selectors.BaseSelector, out: IO[str]) -> bool:
    """One wait: write what came on the daemons' sockets; True once SIGTERM came."""
    stop = False
    for key, _ in sel.select():
        if key.data is None:
            stop = True
        else:
            sock, i = key.data
            _drain(sock, i, out)
    return stop


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m cacc_hil.notify", description=__doc__)
    ap.add_argument("--out", type=Path, required=True, help="JSON-lines file to append to")
    ap.add_argument("address", nargs="+", help="an abstract socket name, @name")
    args = ap.parse_args(argv)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the bench stops it, as it stops the rest
    with open(args.out, "a", encoding="utf-8") as out:
        try:
            record(args.address, out, sys.stdout)
        except OSError as e:
            print(f"cacc_hil.notify: cannot bind {' '.join(args.address)}: {e}",
                  file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
