"""The bench's CAN channels: native vcan when the machine has it, else the bench's relay.

``relay``: one ``cacc_hil.bus.relay`` process serves every channel and records them (it sees
every frame), on an abstract Unix socket; ``relay-tcp``: the same relay on 127.0.0.1 (its
earlier transport, kept so that the benchmarks can measure what TCP costs). ``remote``: one
python-can-remote server per channel, the earlier design, kept so that the benchmarks can
measure the relay against it in the same run.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

from cacc.contract import channel_name
from cacc.errors import BusError
from cacc.extras import missing_extra
from cacc_hil.bus import relay, wire
from caccd.events import Realtime
from caccd.logs import read_record

SERVER_START_TIMEOUT = 10.0  # s


def native_vcan(names: list[str]) -> bool:
    """True when the kernel speaks SocketCAN and every named channel exists and is up."""
    try:
        socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
    except (OSError, AttributeError):
        return False
    for n in names:
        p = Path("/sys/class/net") / n / "operstate"
        if not p.exists() or p.read_text().strip() not in ("up", "unknown"):
            return False
    return True


@dataclass
class Channels:
    names: list[str]  # vcan1 .. vcanN, as the logs call them
    interface: str
    channels: list[str]  # what python-can's Bus(channel=...) takes
    servers: list[subprocess.Popen[str]] = field(default_factory=list)
    recorded: list[Path] = field(default_factory=list)  # logs the transport itself writes
    summaries: list[relay.ChannelSummary] = field(default_factory=list)  # at the relay's close
    realtime: list[Realtime] = field(default_factory=list)  # its realtime lines too

    def close(self) -> list[int | None]:
        codes: list[int | None] = []
        for p in self.servers:
            p.terminate()
        for p in self.servers:
            try:
                out, _ = p.communicate(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()
                out, _ = p.communicate()
            codes.append(p.returncode)
            lines = (out or "").splitlines()
            said = [read_record(ln, relay.LINES, "the relay's output") for ln in lines]
            self.summaries += [s for s in said if isinstance(s, relay.ChannelSummary)]
            self.realtime += [s for s in said if isinstance(s, Realtime)]
        return codes

    @property
    def dropped(self) -> dict[str, int]:
        """Frames the relay refused to a reader that lagged behind, per channel."""
        return {s.channel: s.dropped for s in self.summaries}


def first_line(p: subprocess.Popen[str], limit: int = 512) -> str:
    """A server's first stdout line (its address), read from the pipe a byte at a time.

    A buffered ``readline`` takes whatever else the server has written by then (the relay's
    ``realtime`` line follows its address within milliseconds) into the file object's
    buffer, and ``Channels.close`` reads the pipe itself (``communicate`` with a timeout):
    on a busy machine those lines were lost."""
    assert p.stdout is not None
    fd, got = p.stdout.fileno(), bytearray()
    while len(got) < limit:
        b = os.read(fd, 1)
        if not b or b == b"\n":
            break
        got += b
    return got.decode(errors="replace").strip()


BUSES = ("auto", "socketcan", "relay", "relay-tcp", "remote")


def bring_up(count: int | list[str], prefer: str = "auto", record: Path | None = None
             ) -> Channels:
    """``count`` channels (vcan1 ..) or the ones named; with ``record``, the relay writes
    each to ``record/NAME.log``."""
    names = ([channel_name(i) for i in range(1, count + 1)] if isinstance(count, int)
             else list(count))
    if prefer in ("auto", "socketcan") and native_vcan(names):
        return Channels(names, "socketcan", list(names))
    if prefer == "socketcan":
        raise BusError(f"native vcan channels {', '.join(names)} are not available; create "
                       "them with: sudo modprobe vcan && sudo ip link add dev vcan1 type vcan "
                       "&& sudo ip link set up vcan1 (and so on)")
    if prefer == "remote":
        return _remote_servers(names)
    return _relay(names, record, tcp=prefer == "relay-tcp")


def _relay(names: list[str], record: Path | None, tcp: bool) -> Channels:
    cmd = [sys.executable, "-m", "cacc_hil.bus.relay"] + (["--tcp"] if tcp else [])
    for n in names:
        cmd += ["--channel", n]
    if record is not None:
        cmd += ["--record", str(record)]
    env = dict(os.environ, PYTHONUNBUFFERED="1", OPENBLAS_NUM_THREADS="1")
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True, env=env)
    address = first_line(p)
    chans = Channels(names, "cacc-relay", [f"{address}/{n}" for n in names], [p],
                     [record / f"{n}.log" for n in names] if record is not None else [])
    if not wire.is_relay_address(address, tcp):
        chans.close()
        raise BusError(f"the bench relay did not start (said {address!r})")
    return chans


def _remote_servers(names: list[str]) -> Channels:
    try:
        import can_remote  # noqa: F401
    except ModuleNotFoundError as err:
        raise missing_extra("--bus remote", err) from None
    servers, urls = [], []
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    try:
        for n in names:
            p = subprocess.Popen([sys.executable, "-m", "cacc_hil.bus.busserver", "--channel", n],
                                 stdout=subprocess.PIPE, text=True, env=env)
            servers.append(p)
            url = first_line(p)
            if not url.startswith("ws://127.0.0.1:"):
                raise BusError(f"the bus server for {n} did not start (said {url!r})")
            urls.append(url)
    except BaseException:
        Channels(names, "remote", urls, servers).close()
        raise
    return Channels(names, "remote", urls, servers)
