"""The HIL's fault injector: scenario faults applied to the frames on a follower's channel.

Frame faults act in the order a frame is made: its value (stuck, offset), its alive counter
(repeated, jumping), its payload (CRC, length, raw value out of range, each but the CRC one
re-protected so that only the named defect is present), then its delivery (drop, delay,
duplicate, reorder). Bus faults add traffic (an unknown-ID flood, error frames); radio
faults act on the V2V link; setpoint faults on what the drive-by-wire receives. Every fault
counts the frames it touched, so a run shows that its fault really happened.
"""

from __future__ import annotations

import dataclasses
import heapq
import itertools
import math
from typing import Any

import can
import numpy as np

from cacc.contract import Codec
from cacc.faults import DBC_SIGNAL, Fault
from cacc_hil.hil_records import FaultCount

FLOOD_ID = 0x7F0  # not in the DBC: a babbling node's frames
CRC_FLIP = 0x5A  # XORed into the E2E CRC byte


class Injector:
    def __init__(self, faults: tuple[Fault, ...], codec: Codec, rng: np.random.Generator) -> None:
        self.faults = [f for f in faults if f.kind not in ("sigstop", "sigkill", "sigterm",
                                                             "bus_off")]
        self.codec = codec
        self.rng = rng
        self.touched = [0] * len(self.faults)
        self._stuck: dict[int, Any] = {}
        self._counter: dict[int, int] = {}  # fault -> frozen counter or accumulated jump
        # reorder: the frame waiting for the next, with its channel index
        self._held: dict[int, tuple[int, can.Message]] = {}
        self._delayed: dict[int, list[tuple[float, int, int, can.Message]]] = {}  # i -> heap
        self._order = itertools.count()
        self._flooded: dict[int, int] = {}

    def _active(self, i: int, t: float, name: str | None, kinds: tuple[str, ...]
                ) -> list[tuple[int, Fault]]:
        return [(n, f) for n, f in enumerate(self.faults)
                if f.vehicle == i + 1 and f.kind in kinds and f.frame == name and f.active(t)]

    # -- making a frame ------------------------------------------------------------------------

    def value(self, i: int, name: str, value: Any, t: float) -> Any:
        for n, f in self._active(i, t, name, ("stuck", "offset")):
            assert f.signal is not None
            if f.kind == "stuck":
                held = self._stuck.setdefault(n, getattr(value, f.signal))
                value = dataclasses.replace(value, **{f.signal: held})
            else:
                value = dataclasses.replace(value, **{f.signal: getattr(value, f.signal)
                                                      + f.offset})
            self.touched[n] += 1
        return value

    def counter(self, i: int, name: str, counter: int, t: float, modulo: int | None = None
                ) -> int:
        """The counter frame ``name`` carries; ``modulo``: its cycle (the contract's by
        default, a vehicle message's own otherwise)."""
        for n, f in self._active(i, t, name, ("counter_repeat", "counter_jump")):
            self.touched[n] += 1
            if f.kind == "counter_repeat":
                counter = self._counter.setdefault(n, counter)
            else:
                self._counter[n] = self._counter.get(n, 0) + f.step - 1
                counter += self._counter[n]
        return counter % (modulo or self.codec.counter_modulo)

    def payload(self, i: int, name: str, data: bytes, t: float) -> bytes:
        for n, f in self._active(i, t, name, ("corrupt_crc", "wrong_length", "out_of_range")):
            self.touched[n] += 1
            if f.kind == "corrupt_crc":
                data = bytes([data[0] ^ CRC_FLIP]) + data[1:]
            elif f.kind == "wrong_length":
                data = data[:-1]
            else:
                assert f.signal is not None
                data = self.codec.with_raw_maximum(name, data, DBC_SIGNAL[f.signal])
        return data

    # -- delivering it -------------------------------------------------------------------------

    def route(self, i: int, name: str, msg: can.Message, t: float, k: int = 0
              ) -> list[can.Message]:
        """The frames to put on the bus now in place of ``msg``, on the follower's channel
        ``k`` (where a delayed or held frame goes too)."""
        out = [msg]
        for n, f in self._active(i, t, name, ("drop", "delay", "duplicate", "reorder")):
            if not out:
                break
            self.touched[n] += 1
            if f.kind == "drop":
                if f.rate >= 1.0 or self.rng.random() < f.rate:
                    out = []
            elif f.kind == "delay":
                heap = self._delayed.setdefault(i, [])
                for m in out:
                    heapq.heappush(heap, (t + f.delay, next(self._order), k, m))
                out = []
            elif f.kind == "duplicate":
                out = out + out
            elif n in self._held:  # reorder: this frame overtakes the held one
                out = [*out, self._held.pop(n)[1]]
            else:
                self._held[n] = (k, out[-1])
                out = out[:-1]
        return out

    def due(self, i: int, t: float) -> list[tuple[int, can.Message]]:
        """Follower i's delayed frames now due, a held reordered frame once its fault ended,
        and the flood and error frames of this instant (on its first channel), each with
        its channel index."""
        out: list[tuple[int, can.Message]] = []
        heap = self._delayed.get(i)
        while heap and heap[0][0] <= t + 1e-9:
            _t, _n, k, m = heapq.heappop(heap)
            out.append((k, m))
        for n, f in enumerate(self.faults):
            if f.vehicle != i + 1:
                continue
            if f.kind == "reorder" and n in self._held and not f.active(t):
                out.append(self._held.pop(n))  # (channel index, frame)
            if f.kind in ("flood", "error_frames") and f.active(t):
                want = int((t - f.start) / f.period + 1e-6) + 1
                for _ in range(want - self._flooded.get(n, 0)):
                    out.append((0, self._traffic(f)))
                    self.touched[n] += 1
                self._flooded[n] = want
        return out

    def next_due(self, i: int, t: float) -> float:
        """The scenario time at which ``due(i, ...)`` next has something, inf if never."""
        heap = self._delayed.get(i)
        when = heap[0][0] if heap else math.inf
        for n, f in enumerate(self.faults):
            if f.vehicle != i + 1:
                continue
            if f.kind == "reorder" and n in self._held:
                when = min(when, max(t, f.end + 1e-9))
            if f.kind in ("flood", "error_frames"):
                nxt = f.start + self._flooded.get(n, 0) * f.period
                if nxt < f.end:
                    when = min(when, nxt)
        return when

    @staticmethod
    def _traffic(f: Fault) -> can.Message:
        if f.kind == "flood":
            return can.Message(arbitration_id=FLOOD_ID, is_extended_id=False,
                               data=bytes(range(8)))
        # an error frame as SocketCAN reports one: CAN_ERR_PROT (protocol violation)
        return can.Message(arbitration_id=0x008, is_extended_id=False, is_error_frame=True,
                           data=bytes(8))

    # -- the V2V link and the setpoints ---------------------------------------------------------

    def radio(self, i: int, t: float) -> tuple[bool, float]:
        """(lost, extra latency in s) for a V2V frame submitted to follower i's radio now."""
        lost, extra = False, 0.0
        for n, f in self._active(i, t, None, ("v2v_loss", "v2v_latency")):
            self.touched[n] += 1
            if f.kind == "v2v_loss":
                lost = lost or f.rate >= 1.0 or bool(self.rng.random() < f.rate)
            else:
                extra += f.delay
        return lost, extra

    def setpoint(self, i: int, data: bytes, t: float) -> bytes | None:
        """What follower i's drive-by-wire receives of a setpoint; None: lost on the wire."""
        for n, f in self._active(i, t, "ACC_SETPOINT", ("drop", "corrupt_crc")):
            self.touched[n] += 1
            if f.kind == "drop":
                if f.rate >= 1.0 or self.rng.random() < f.rate:
                    return None
            else:
                data = bytes([data[0] ^ CRC_FLIP]) + data[1:]
        return data

    def summary(self) -> list[FaultCount]:
        return [FaultCount(f.describe(), f.kind, f.vehicle, f.start, f.duration, c)
                for f, c in zip(self.faults, self.touched, strict=True)]
