"""Records every channel to a candump-format log (python-can's .log writer).

The files read with ``can.LogReader`` and with ``cantools decode`` (candump -L lines).
"""

from __future__ import annotations

from pathlib import Path

import can


class Recorder:
    def __init__(self, interface: str, channels: list[str], names: list[str], out: Path) -> None:
        out.mkdir(parents=True, exist_ok=True)
        self.paths = [out / f"{n}.log" for n in names]
        self.buses = [can.Bus(interface=interface, channel=ch) for ch in channels]
        self.writers = [can.CanutilsLogWriter(p, channel=n) for p, n in zip(self.paths, names,
                                                                              strict=True)]
        self.notifiers = [can.Notifier(b, [w]) for b, w in zip(self.buses, self.writers,
                                                                strict=True)]

    def stop(self) -> list[Path]:
        for n in self.notifiers:
            n.stop(timeout=1.0)
        for w in self.writers:
            w.stop()
        for b in self.buses:
            b.shutdown()
        return self.paths
