"""The world's inputs as its shell fed them, and their replay into a fresh world.

The HIL's shell writes every input it gave ``World`` (each frame with the instant it was
read and its bus age, each timer wake-up) to ``hil_inputs.npz`` beside the trajectories.
``replay`` feeds them to a new world, with no bus and no clock: the world is a pure step, so
it gives the run's trajectories bit for bit, and a bench run's HIL can be stepped and
inspected offline. Columns of numbers, not a list of tuples: the shell appends to it in real
time, and objects the collector tracks would make it pause longer as the run grows.
"""

from __future__ import annotations

import math
from array import array
from pathlib import Path

import numpy as np

from cacc.scenario import Scenario
from cacc_hil.world.model import World

FRAME, WAKE = 0, 1  # what a row is
DATA_BYTES = 8  # a classic CAN frame's payload at most
NAME = "hil_inputs.npz"


class Journal:
    def __init__(self) -> None:
        self.kind = array("b")
        self.channel = array("l")  # FRAME: the follower index
        self.bus = array("b")  # FRAME: the follower's channel index (its profile's order)
        self.frame_id = array("l")
        self.dlc = array("b")
        self.data = bytearray()  # DATA_BYTES a row
        self.now = array("d")  # clock s
        self.extra = array("d")  # FRAME: bus age (nan: no stamp); WAKE: s waited

    def __len__(self) -> int:
        return len(self.kind)

    def frame(self, i: int, frame_id: int, data: bytes, now: float, age: float | None,
              k: int = 0) -> None:
        self._row(FRAME, i, frame_id, data, now, math.nan if age is None else age, k)

    def wake(self, now: float, waited: float) -> None:
        self._row(WAKE, -1, 0, b"", now, waited)

    def _row(self, kind: int, i: int, frame_id: int, data: bytes, now: float,
             extra: float, k: int = 0) -> None:
        self.kind.append(kind)
        self.channel.append(i)
        self.bus.append(k)
        self.frame_id.append(frame_id)
        self.dlc.append(len(data))
        self.data += data[:DATA_BYTES].ljust(DATA_BYTES, b"\0")
        self.now.append(now)
        self.extra.append(extra)

    def save(self, out: Path) -> None:
        np.savez(out / NAME, kind=np.frombuffer(self.kind, np.int8),
                 channel=np.frombuffer(self.channel, np.int64),
                 bus=np.frombuffer(self.bus, np.int8),
                 frame_id=np.frombuffer(self.frame_id, np.int64),
                 dlc=np.frombuffer(self.dlc, np.int8),
                 data=np.frombuffer(bytes(self.data), np.uint8).reshape(-1, DATA_BYTES),
                 now=np.frombuffer(self.now), extra=np.frombuffer(self.extra))

    @classmethod
    def load(cls, out: Path) -> Journal:
        d = np.load(out / NAME)
        j = cls()
        j.kind.extend(d["kind"].tolist())
        j.channel.extend(d["channel"].tolist())
        j.bus.extend(d["bus"].tolist())
        j.frame_id.extend(d["frame_id"].tolist())
        j.dlc.extend(d["dlc"].tolist())
        j.data += d["data"].tobytes()
        j.now.extend(d["now"].tolist())
        j.extra.extend(d["extra"].tolist())
        return j


def replay(sc: Scenario, journal: Journal) -> World:
    """A new world for ``sc``, fed every input of ``journal`` in order."""
    world = World(sc)
    for r in range(len(journal)):
        now, extra = journal.now[r], journal.extra[r]
        if journal.kind[r] == WAKE:
            world.wake(now, extra)
        else:
            data = bytes(journal.data[r * DATA_BYTES:r * DATA_BYTES + journal.dlc[r]])
            world.on_frame(journal.channel[r], journal.frame_id[r], data, now,
                           None if math.isnan(extra) else extra, journal.bus[r])
        world.outbox.clear()
        world.happened.clear()
    return world
