"""What qemu's TCG code cache did during a VM run, read from its monitor's ``info jit``.

TCG translates guest code into host code and keeps the translations in a buffer of fixed
size (qemu's ``tb-size``). When the buffer is full, qemu throws all of it away at once and
every guest process runs its hot code through the translator again, and for about a second
the bench needs twice the CPU: one CI run of the VM stage failed with that signature (the
guest from 60 % to 100 % busy at once, a daemon without a setpoint for 45 ms of scenario
time, counted as a bench overload) while the 512 MiB buffer filled once a stage.
``cacc_hil.suites.vm`` sizes the buffer so that it never fills, and this watch records that it did
not: the translation count and the flush count, polled through the monitor's Unix socket
while the guest runs.
"""

from __future__ import annotations

import itertools
import re
import socket
import threading
import time
from dataclasses import dataclass
from pathlib import Path

POLL = 5.0  # s between two questions to the monitor
TIMEOUT = 3.0  # s the monitor has to answer one
PROMPT = b"(qemu) "


@dataclass(frozen=True)
class JitSample:
    wall: float  # host time.time() of the answer
    translations: int  # "TB count": translated blocks in the buffer now
    flushes: int  # "TB flush count": times the whole buffer was thrown away
    code_bytes: int  # "gen code size": host code in the buffer now...
    buffer_bytes: int  # ...of this much


def parse(text: str, wall: float) -> JitSample | None:
    """The counts in one ``info jit`` answer; None when it has not both."""
    tbs = re.search(r"^TB count\s+(\d+)", text, re.MULTILINE)
    flushes = re.search(r"^TB flush count\s+(\d+)", text, re.MULTILINE)
    size = re.search(r"^gen code size\s+(\d+)/(\d+)", text, re.MULTILINE)
    if tbs is None or flushes is None or size is None:
        return None
    return JitSample(wall, int(tbs.group(1)), int(flushes.group(1)), int(size.group(1)),
                     int(size.group(2)))


def ask(path: Path, command: str = "info jit", timeout: float = TIMEOUT) -> str:
    """One human-monitor command's answer: the text between its echo and the next prompt."""
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
        s.settimeout(timeout)
        s.connect(str(path))
        _read_to_prompt(s)  # the banner
        s.sendall(command.encode() + b"\n")
        return _read_to_prompt(s).decode(errors="replace").replace("\r", "")


def _read_to_prompt(s: socket.socket) -> bytes:
    data = b""
    while not data.endswith(PROMPT):
        chunk = s.recv(65536)
        if not chunk:
            break
        data += chunk
    return data


class JitWatch:
    """Asks the monitor at ``path`` every ``period`` s until stopped; keeps what it said."""

    def __init__(self, path: Path, period: float = POLL) -> None:
        self.path = path
        self.period = period
        self.samples: list[JitSample] = []
        self.unanswered = 0  # questions the monitor did not answer (not up yet, gone)
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._run, name="jit-watch", daemon=True)

    def start(self) -> JitWatch:
        self._thread.start()
        return self

    def _run(self) -> None:
        while not self._done.wait(self.period):
            try:
                sample = parse(ask(self.path), time.time())
            except OSError:
                sample = None
            if sample is None:
                self.unanswered += 1
            else:
                self.samples.append(sample)

    def stop(self) -> JitSummary:
        self._done.set()
        self._thread.join(TIMEOUT + 1.0)
        return summary(self.samples, self.unanswered)


@dataclass(frozen=True)
class JitSummary:
    """The flushes seen (with the host times of the answers that first showed each) and the
    largest translation count; ``flushes`` is None when the monitor never answered."""
    flushes: int | None
    flushed_by_wall: list[float]
    peak_translations: int | None
    peak_buffer_share: float | None
    answers: int
    unanswered: int
    last: JitSample | None


def summary(samples: list[JitSample], unanswered: int = 0) -> JitSummary:
    grew = [b.wall for a, b in itertools.pairwise(samples) if b.flushes > a.flushes]
    return JitSummary(
        flushes=samples[-1].flushes if samples else None,
        flushed_by_wall=[round(w, 1) for w in grew],
        peak_translations=max((s.translations for s in samples), default=None),
        peak_buffer_share=max((round(s.code_bytes / s.buffer_bytes, 3)
                               for s in samples if s.buffer_bytes), default=None),
        answers=len(samples), unanswered=unanswered,
        last=samples[-1] if samples else None)
