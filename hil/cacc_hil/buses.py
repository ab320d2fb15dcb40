"""The bench's CAN channels: native vcan when the machine has it, else python-can-remote."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

from cacc.errors import BusError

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

    def close(self) -> list[int | None]:
        codes: list[int | None] = []
        for p in self.servers:
            p.terminate()
        for p in self.servers:
            try:
                codes.append(p.wait(5))
            except subprocess.TimeoutExpired:
                p.kill()
                codes.append(p.wait())
        return codes


def bring_up(count: int, prefer: str = "auto") -> Channels:
    names = [f"vcan{i}" for i in range(1, count + 1)]
    if prefer in ("auto", "socketcan") and native_vcan(names):
        return Channels(names, "socketcan", list(names))
    if prefer == "socketcan":
        raise BusError(f"native vcan channels {', '.join(names)} are not available; create "
                       "them with: sudo modprobe vcan && sudo ip link add dev vcan1 type vcan "
                       "&& sudo ip link set up vcan1 (and so on)")
    servers, urls = [], []
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    try:
        for n in names:
            p = subprocess.Popen([sys.executable, "-m", "cacc_hil.busserver", "--channel", n],
                                 stdout=subprocess.PIPE, text=True, env=env)
            servers.append(p)
            assert p.stdout is not None
            url = p.stdout.readline().strip()
            if not url.startswith("ws://127.0.0.1:"):
                raise BusError(f"the bus server for {n} did not start (said {url!r})")
            urls.append(url)
    except BaseException:
        Channels(names, "remote", urls, servers).close()
        raise
    return Channels(names, "remote", urls, servers)
