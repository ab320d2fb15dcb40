"""The bench's cross-process CAN: every channel in one small relay process.

    python -m cacc_hil.bus.relay --channel vcan1 --channel vcan2 [--record DIR] [--tcp [--port N]]

Listens on an abstract Unix socket of its own (``@cacc-relay-PID-N``, no file, gone with
the process) and prints that address as its first stdout line; with ``--tcp``, on 127.0.0.1
at a port the kernel picks (``127.0.0.1:PORT``). Clients are python-can buses
(``interface="cacc-relay"``, ``channel="@cacc-relay-PID-N/vcan1"`` or
``"127.0.0.1:PORT/vcan1"``, see ``cacc_hil.bus.relaybus``). The Unix socket is the default
because loopback TCP costs every send and receive the TCP stack, on both sides: measured by
``bench/footprint.py --bus relay-tcp`` against ``--bus relay``. A daemon under the
production unit may use it as it is (AF_UNIX is allowed for sd_notify); TCP needs the
bench drop-in. Like a kernel vcan channel, a frame one client sends reaches every other
client of that channel, not the sender.

Because it sees every frame, the relay also records: with ``--record DIR`` each channel is
written to ``DIR/<channel>.log`` in candump -L format, stamped when the frame arrived.

A slow reader never holds up the others: every client has its own bounded queue (like a
SocketCAN socket's receive queue), and a frame that does not fit is dropped for that client
alone and counted. One thread, one epoll loop, and a burst of frames from one sender is
forwarded with one ``send`` per receiver; the recordings are written by a thread of their own.
Once listening it locks its memory (``caccd.rt.lock_touched``) and prints the result as an
``event=realtime setting=lock_memory`` line. On SIGTERM/SIGINT it flushes the recordings
and prints one ``event=relay_summary`` line per channel.
"""

from __future__ import annotations

import argparse
import contextlib
import itertools
import os
import queue
import selectors
import signal
import socket
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, ClassVar

from cacc_hil.bus import wire
from caccd import logs
from caccd.events import Realtime
from caccd.rt import lock_touched

QUEUE_LIMIT = 1024 * wire.SIZE  # bytes a receiver may lag behind before frames drop
SOCKET_BUFFER = 32 * 1024  # bytes: the kernel's share of a receiver's queue
FLUSH_PERIOD = 1.0  # s between flushes of the recordings
READ_SIZE = 64 * 1024
COALESCE_ROUNDS = 4  # non-blocking looks for more input before a loop iteration sends
_NUMBERS = itertools.count(1)  # one abstract name per relay, several in one process too


def listen(tcp_port: int | None) -> tuple[socket.socket, str]:
    """The listening socket and the address clients give: an abstract Unix socket
    (``@name``), or with ``tcp_port`` 127.0.0.1 at that port (0: the kernel picks)."""
    if tcp_port is not None:
        sock = socket.create_server((wire.HOST, tcp_port))
        return sock, f"{wire.HOST}:{sock.getsockname()[1]}"
    name = wire.written(f"{wire.NAME_PREFIX}{os.getpid()}-{next(_NUMBERS)}")
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    sock.bind(wire.bound(name))
    sock.listen()
    return sock, name


@dataclass(eq=False)
class Client:
    sock: socket.socket
    name: str = ""  # the channel, once the client said hello
    rx: bytearray = field(default_factory=bytearray)
    tx: bytearray = field(default_factory=bytearray)  # waiting for the socket to drain
    pending: bytearray = field(default_factory=bytearray)  # collected this loop iteration
    frames_in: int = 0
    dropped: int = 0  # frames for this client that its full queue refused


@dataclass
class Channel:
    name: str
    clients: list[Client] = field(default_factory=list)
    frames: int = 0
    dropped: int = 0  # of clients that have left, too


class Writer:
    """Writes the recordings from its own thread: a write to a file can block for tens of
    milliseconds (page-cache writeback), and the forwarding loop must never wait for it."""

    def __init__(self, record: Path, names: list[str]) -> None:
        record.mkdir(parents=True, exist_ok=True)
        self.files: dict[str, IO[str]] = {
            n: open(record / f"{n}.log", "w", encoding="ascii", buffering=1 << 16)  # noqa: SIM115
            for n in names}
        self.queue: queue.SimpleQueue[tuple[str, bytes] | None] = queue.SimpleQueue()
        self.thread = threading.Thread(target=self._run, daemon=True, name="relay-writer")
        self.thread.start()

    def put(self, channel: str, chunk: bytes) -> None:
        self.queue.put((channel, chunk))

    def _run(self) -> None:
        flushed = time.monotonic()
        while True:
            try:
                item = self.queue.get(timeout=FLUSH_PERIOD)
            except queue.Empty:
                item = ("", b"")
            if item is None:
                break
            name, chunk = item
            if chunk:
                self.files[name].write(wire.candump_lines(chunk, name))
            if time.monotonic() - flushed >= FLUSH_PERIOD:
                flushed = time.monotonic()
                for f in self.files.values():
                    f.flush()
        for f in self.files.values():
            f.close()

    def close(self) -> None:
        self.queue.put(None)
        self.thread.join(10.0)


class Relay:
    def __init__(self, channels: list[str], record: Path | None = None,
                 tcp_port: int | None = None) -> None:
        self.channels = {n: Channel(n) for n in channels}
        self.writer = Writer(record, channels) if record is not None else None
        self.listener, self.address = listen(tcp_port)
        self.listener.setblocking(False)
        self.sel = selectors.DefaultSelector()
        self.sel.register(self.listener, selectors.EVENT_READ, None)
        self._wake_r, self._wake_w = socket.socketpair()
        self._wake_r.setblocking(False)
        self._wake_w.setblocking(False)
        self.sel.register(self._wake_r, selectors.EVENT_READ, "wake")
        self.running = True
        self._dirty: dict[Client, None] = {}  # readers with frames collected, in order

    # -- connections ---------------------------------------------------------------------------

    def _accept(self) -> None:
        sock, _ = self.listener.accept()
        sock.setblocking(False)
        if sock.family != socket.AF_UNIX:
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, SOCKET_BUFFER)
        self.sel.register(sock, selectors.EVENT_READ, Client(sock))

    def _hello(self, c: Client) -> bool:
        end = c.rx.find(b"\n")
        if end < 0:
            return len(c.rx) < 256 or self._drop(c)
        line, c.rx = bytes(c.rx[:end]), c.rx[end + 1:]
        name = line.removeprefix(wire.HELLO).decode(errors="replace")
        if not line.startswith(wire.HELLO) or name not in self.channels:
            why = f"ERR no channel {name!r} here (have {', '.join(self.channels)})\n"
            c.sock.send(why.encode())
            return self._drop(c)
        c.name = name
        c.sock.send(wire.OK)
        self.channels[name].clients.append(c)
        return True

    def _drop(self, c: Client) -> bool:
        self.sel.unregister(c.sock)
        c.sock.close()
        ch = self.channels.get(c.name)
        if ch is not None and c in ch.clients:
            ch.clients.remove(c)
            ch.dropped += c.dropped
        return False

    # -- frames ------------------------------------------------------------------------------

    def _readable(self, c: Client) -> None:
        try:
            data = c.sock.recv(READ_SIZE)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            data = b""
        if not data:
            self._drop(c)
            return
        c.rx += data
        if not c.name and (not self._hello(c) or not c.name):
            return
        n = len(c.rx) - len(c.rx) % wire.SIZE
        if n:
            chunk = c.rx[:n]
            del c.rx[:n]
            self._forward(c, chunk)

    def _forward(self, sender: Client, chunk: bytearray) -> None:
        now = time.time()
        for off in range(0, len(chunk), wire.SIZE):
            wire.STAMP.pack_into(chunk, off, now)
        frames = len(chunk) // wire.SIZE
        sender.frames_in += frames
        ch = self.channels[sender.name]
        ch.frames += frames
        if self.writer is not None:
            self.writer.put(ch.name, bytes(chunk))
        for c in ch.clients:
            if c is not sender:
                self._queue(c, chunk, frames)

    def _queue(self, c: Client, chunk: bytearray, frames: int) -> None:
        """Collect ``chunk`` for ``c``; ``_flush`` sends what a loop iteration collected."""
        if len(c.tx) + len(c.pending) + len(chunk) > QUEUE_LIMIT:
            c.dropped += frames
            return
        c.pending += chunk
        self._dirty[c] = None

    def _flush(self) -> None:
        """One send per reader for everything this iteration read: a sender's burst reaches
        each reader as one burst (one wake-up there), however the kernel split it."""
        for c in self._dirty:
            data, c.pending = c.pending, bytearray()
            if c.tx:  # already waiting for the socket to drain: keep the order
                c.tx += data
                continue
            try:
                sent = c.sock.send(data)
            except (BlockingIOError, InterruptedError):
                sent = 0
            except OSError:
                continue  # the read side notices and drops the client
            if sent < len(data):
                c.tx += data[sent:]
                self.sel.modify(c.sock, selectors.EVENT_READ | selectors.EVENT_WRITE, c)
        self._dirty.clear()

    def _writable(self, c: Client) -> None:
        try:
            sent = c.sock.send(c.tx)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            c.tx.clear()
            return
        del c.tx[:sent]
        if not c.tx:
            self.sel.modify(c.sock, selectors.EVENT_READ, c)

    # -- loop --------------------------------------------------------------------------------

    def stop(self) -> None:
        self.running = False
        with contextlib.suppress(OSError):
            self._wake_w.send(b"x")

    def serve(self) -> None:
        while self.running:
            ready = self.sel.select()
            for _ in range(COALESCE_ROUNDS):  # what arrived meanwhile goes out with it
                self._handle(ready)
                ready = self.sel.select(0)
                if not ready:
                    break
            else:
                self._handle(ready)
            self._flush()

    def _handle(self, ready: list[tuple[selectors.SelectorKey, int]]) -> None:
        for key, events in ready:
            what = key.data
            if what is None:
                self._accept()
            elif what == "wake":
                self._wake_r.recv(64)
            else:
                if events & selectors.EVENT_WRITE:
                    self._writable(what)
                if events & selectors.EVENT_READ:
                    self._readable(what)

    def close(self) -> None:
        for key in list(self.sel.get_map().values()):
            if isinstance(key.data, Client):
                self._drop(key.data)
        self.sel.close()
        self.listener.close()
        self._wake_r.close()
        self._wake_w.close()
        if self.writer is not None:
            self.writer.close()

    def summary(self) -> list[ChannelSummary]:
        return [ChannelSummary(ch.name, ch.frames,
                               ch.dropped + sum(c.dropped for c in ch.clients))
                for ch in self.channels.values()]


@dataclass(frozen=True)
class ChannelSummary:
    """One channel at the relay's close: its ``relay_summary`` line, which the bench reads
    (``buses.Channels``) through this type."""

    EVENT: ClassVar[str] = "relay_summary"
    channel: str
    frames: int  # frames the relay carried on it
    dropped: int  # frames refused to a reader that lagged behind


LINES: dict[str, type[Any]] = {ChannelSummary.EVENT: ChannelSummary, Realtime.EVENT: Realtime}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m cacc_hil.bus.relay", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--channel", action="append", required=True, help="a channel to serve")
    ap.add_argument("--record", type=Path, help="write DIR/<channel>.log (candump -L)")
    ap.add_argument("--tcp", action="store_true",
                    help="listen on 127.0.0.1 instead of an abstract Unix socket")
    ap.add_argument("--port", type=int, default=0,
                    help="with --tcp, the port (0: the kernel picks)")
    args = ap.parse_args(argv)
    if args.port and not args.tcp:
        ap.error("--port needs --tcp (without it the relay listens on a Unix socket)")
    relay = Relay(args.channel, args.record, args.port if args.tcp else None)
    signal.signal(signal.SIGTERM, lambda *_: relay.stop())
    signal.signal(signal.SIGINT, lambda *_: relay.stop())
    print(relay.address, flush=True)
    # it carries every frame of the bench: none of its pages read back from disk mid-run
    locked = lock_touched()
    print(logs.line(event=locked.EVENT, **logs.record_fields(locked)), flush=True)
    try:
        relay.serve()
    finally:
        summary = relay.summary()
        relay.close()
        for row in summary:
            print(logs.line(event=row.EVENT, **logs.record_fields(row)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
