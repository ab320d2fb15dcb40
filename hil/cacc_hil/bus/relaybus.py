"""python-can interface ``cacc-relay``: a bus on one channel of the bench's relay.

    can.Bus(interface="cacc-relay", channel="@cacc-relay-PID-N/vcan1", can_filters=[...])
    can.Bus(interface="cacc-relay", channel="127.0.0.1:PORT/vcan1")  # a relay run with --tcp

Registered through python-can's ``can.interface`` entry point, so the daemon, the HIL and
any tool open it as any other bus (``caccd --interface cacc-relay --channel ...``). The
channel is the address the relay printed (``@name``: its abstract Unix socket; or
``HOST:PORT``) and the channel's name. It reads
one record per ``recv`` (one syscall, like the socketcan interface), so the socket stays
readable while frames wait and ``can.Notifier``'s ``add_reader`` sees every one. Filters are
applied by python-can in the client. A full send queue raises ``CanOperationError`` at once,
as a full SocketCAN queue raises ENOBUFS.
"""

from __future__ import annotations

import errno
import select
import socket
import time
from typing import Any

import can

from cacc_hil.bus import wire

CONNECT_TIMEOUT = 5.0  # s


def parse_channel(channel: str) -> tuple[str | tuple[str, int], str]:
    """``@NAME/CHANNEL`` or ``HOST:PORT/CHANNEL`` -> (the relay's address: an abstract Unix
    socket's name or a TCP address, the channel); one clear error otherwise."""
    address, sep, name = channel.partition("/")
    if address.startswith(wire.ABSTRACT) and len(address) > 1 and sep and name:
        return wire.bound(address), name
    host, _, port = address.rpartition(":")
    if not sep or not name or not host or not port.isdigit():
        raise can.CanInitializationError(
            f"cacc-relay channel {channel!r} is not @NAME/CHANNEL or HOST:PORT/CHANNEL "
            "(e.g. @cacc-relay-4242-1/vcan1, as the relay printed it, and the channel)")
    return (host, int(port)), name


def _connect(address: str | tuple[str, int]) -> socket.socket:
    if isinstance(address, tuple):
        sock = socket.create_connection(address, timeout=CONNECT_TIMEOUT)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        return sock
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        sock.settimeout(CONNECT_TIMEOUT)
        sock.connect(address)
    except OSError:
        sock.close()
        raise
    return sock


def _shown(address: str | tuple[str, int]) -> str:
    return f"{address[0]}:{address[1]}" if isinstance(address, tuple) else wire.written(address)


def _line(sock: socket.socket, limit: int = 256) -> bytes:
    """The relay's answer line, read byte by byte: frames may follow it at once."""
    out = b""
    while not out.endswith(b"\n") and len(out) < limit:
        got = sock.recv(1)
        if not got:
            break
        out += got
    return out


def open_client(channel: str) -> tuple[socket.socket, str, str]:
    """A non-blocking connection to one channel of the relay, greeted and accepted:
    (the socket, the channel's name, where the relay is, as printed). Raises
    CanInitializationError in one line when the relay is not there or refuses."""
    address, name = parse_channel(str(channel))
    where = _shown(address)
    try:
        sock = _connect(address)
        sock.sendall(wire.HELLO + name.encode() + b"\n")
        answer = _line(sock)
    except OSError as err:
        raise can.CanInitializationError(
            f"cannot reach the bench relay at {where} ({err.strerror or err}); "
            "is `cacc bench` (or `python -m cacc_hil.bus.relay`) running?") from err
    if answer != wire.OK:
        sock.close()
        text = answer.decode(errors="replace").strip() or "connection closed"
        raise can.CanInitializationError(f"the relay at {where} refused {name}: {text}")
    sock.setblocking(False)
    return sock, name, where


class RelayBus(can.BusABC):
    def __init__(self, channel: str, can_filters: can.typechecking.CanFilters | None = None,
                 **kwargs: Any) -> None:
        sock, name, where = open_client(channel)
        self._sock = sock
        self._partial = b""
        self.channel = name
        self.channel_info = f"cacc-relay {name} at {where}"
        super().__init__(channel=channel, can_filters=can_filters, **kwargs)

    def fileno(self) -> int:
        return self._sock.fileno()

    def _read_record(self, timeout: float | None) -> bytes | None:
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            try:
                data = self._sock.recv(wire.SIZE - len(self._partial))
            except (BlockingIOError, InterruptedError):
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and left <= 0:
                    return None
                select.select([self._sock], [], [], left)
                continue
            except OSError as err:
                raise can.CanOperationError(f"{self.channel_info}: {err}") from err
            if not data:
                raise can.CanOperationError(f"{self.channel_info}: the relay closed the "
                                            "connection")
            record = self._partial + data
            if len(record) == wire.SIZE:
                self._partial = b""
                return record
            self._partial = record

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        record = self._read_record(timeout)
        if record is None:
            return None, False
        ts, can_id, flags, dlc, data = wire.RECORD.unpack(record)
        msg = can.Message(timestamp=ts, arbitration_id=can_id, data=data[:dlc],
                          is_extended_id=bool(flags & wire.EXTENDED),
                          is_remote_frame=bool(flags & wire.REMOTE),
                          is_error_frame=bool(flags & wire.ERROR), channel=self.channel,
                          is_rx=True, check=False)
        if flags & wire.REMOTE:
            msg.dlc = dlc
        return msg, False

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if msg.is_fd or msg.dlc > 8:
            raise can.CanOperationError("cacc-relay carries classic CAN frames only")
        flags = ((wire.EXTENDED if msg.is_extended_id else 0)
                 | (wire.REMOTE if msg.is_remote_frame else 0)
                 | (wire.ERROR if msg.is_error_frame else 0))
        record = wire.RECORD.pack(0.0, msg.arbitration_id, flags, msg.dlc, bytes(msg.data))
        view = memoryview(record)
        deadline = None if timeout is None else time.monotonic() + timeout
        while view:
            try:
                view = view[self._sock.send(view):]
            except (BlockingIOError, InterruptedError):
                left = None if deadline is None else deadline - time.monotonic()
                if (left is not None and left <= 0) and len(view) == wire.SIZE:
                    raise can.CanOperationError(f"{self.channel_info}: send queue full",
                                                error_code=errno.ENOBUFS) from None
                # a record half sent must be finished, or the stream loses its framing
                select.select([], [self._sock], [], left if len(view) == wire.SIZE else 1.0)
            except OSError as err:
                raise can.CanOperationError(f"{self.channel_info}: {err}") from err

    def shutdown(self) -> None:
        super().shutdown()
        self._sock.close()
