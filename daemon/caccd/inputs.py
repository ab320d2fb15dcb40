"""Received inputs: decoding, E2E sequence checks, physical plausibility and freshness.

Every frame is decoded with the DBC. Per input:

* a CRC mismatch, wrong length, invalid counter or out-of-range value drops the frame and
  counts it; ``bad_frames`` of them in a row make the input invalid until a good frame;
* a repeated alive counter is no new data (the input keeps ageing);
* a counter jump counts the frames lost in between; a counter behind the newest (a
  reordered or late frame) is no new data either, and is counted; after a timeout any new
  counter is taken (the sender may have restarted), a repeated one never;
* a radar spacing that jumps by more than ``limits.spacing_jump`` from the previous one
  carried forward at its relative speed is implausible (a glitch or a target switch), until
  the radar has timed out and the new target is taken;
* the input is fresh while its newest good frame is younger than its timeout.

Times here are ``time.monotonic()`` seconds taken at receipt: CAN timestamps are wall-clock.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import can

from cacc.config import VehicleConfig
from cacc.contract import (
    Codec,
    ImuAccel,
    RadarTarget,
    Received,
    V2vState,
    WheelSpeed,
    check_counter,
)
from cacc.control import PredecessorHistory
from cacc.errors import FrameError
from cacc.modes import CHANNEL_CODES, Code, Reason

from .step import Sample

ALIGN_WINDOW = 100  # V2V arrivals over which the smallest lag sets the alignment
ACCEL_PLAUSIBLE = 15.0  # m/s^2, beyond any road vehicle's longitudinal capability


@dataclass
class InputChannel:
    """Freshness and sequence bookkeeping of one input."""

    name: str
    timeout: float  # s
    bad_limit: int
    modulo: int  # the alive counter's cycle (the DBC's Counter)
    value: Any = None
    rx_time: float = -math.inf
    counter: int | None = None
    consecutive_bad: int = 0
    counts: dict[str, int] = field(default_factory=dict)

    def _count(self, key: str, n: int = 1) -> None:
        self.counts[key] = self.counts.get(key, 0) + n

    @property
    def valid(self) -> bool:
        return self.value is not None and self.consecutive_bad < self.bad_limit

    def fresh(self, now: float) -> bool:
        return self.valid and now - self.rx_time <= self.timeout

    def age(self, now: float) -> float:
        return now - self.rx_time

    def reject(self, reason: str) -> None:
        self._count(reason)
        self.consecutive_bad += 1

    def accept(self, rec: Received, now: float) -> bool:
        """Take a good frame; False when it carries no new data (repeated or old counter)."""
        self._count("frames")
        self.consecutive_bad = 0
        if rec.counter is not None and self.counter is not None:
            in_sequence = now - self.rx_time <= self.timeout
            seq = check_counter(rec.counter, self.counter, self.modulo, in_sequence)
            if seq.stale:
                self._count(seq.stale)
                return False
            if in_sequence and seq.lost:  # after a timeout the gap is not counted as lost
                self._count("lost", seq.lost)
        self.counter = rec.counter
        self.value = rec.value
        self.rx_time = now
        return True

    def problem(self, now: float) -> Reason | None:
        never, invalid, timeout = CHANNEL_CODES[self.name]
        if self.value is None:
            return Reason(never, f"{self.name} never received")
        if self.consecutive_bad >= self.bad_limit:
            return Reason(invalid,
                          f"{self.name} invalid ({self.consecutive_bad} bad frames in a row)")
        if now - self.rx_time > self.timeout:
            return Reason(timeout, f"{self.name} timeout ({(now - self.rx_time) * 1000:.0f} ms)")
        return None


class V2vAlignment:
    """Maps the sender's tick numbers onto this receiver's ticks.

    The offset is the smallest (receiver tick - sender tick) over the last ALIGN_WINDOW
    arrivals: jitter only ever delays a frame, so the minimum is the channel's own latency,
    and the sliding window follows a slow drift between the two vehicles' clocks.
    """

    def __init__(self, seq_modulo: int) -> None:
        self.seq_modulo = seq_modulo  # V2V SeqNr's wrap (the DBC's signal width)
        self.offset: int | None = None
        self._lags: deque[int] = deque(maxlen=ALIGN_WINDOW)
        self._last_seq: int | None = None

    def reset(self) -> None:
        self.offset = None
        self._lags.clear()
        self._last_seq = None

    def unwrap(self, seq8: int) -> int:
        if self._last_seq is None:
            return seq8
        step = (seq8 - self._last_seq) % self.seq_modulo
        if step >= self.seq_modulo // 2:  # older than the newest: a late or reordered frame
            step -= self.seq_modulo
        return self._last_seq + step

    def arrived(self, seq: int, rx_tick: int) -> None:
        if self._last_seq is None or seq > self._last_seq:
            self._last_seq = seq
        self._lags.append(rx_tick - seq)
        self.offset = min(self._lags)

    def current(self, tick: int) -> int | None:
        return None if self.offset is None else tick - self.offset


class Inputs:
    """Everything received, ready to be sampled by the tick."""

    def __init__(self, cfg: VehicleConfig, codec: Codec, pred: PredecessorHistory) -> None:
        t, ts = cfg.timeouts, cfg.ts
        self.cfg = cfg
        self.codec = codec
        self.pred = pred
        m = codec.counter_modulo
        self.radar = InputChannel("radar", t.radar * ts, t.bad_frames, m)
        self.wheel = InputChannel("wheel speed", t.wheel_speed * ts, t.bad_frames, m)
        self.imu = InputChannel("IMU", t.imu * ts, t.bad_frames, m)
        self.v2v = InputChannel("V2V", t.v2v * ts, t.bad_frames, m)
        self.hmi = InputChannel("HMI", t.hmi * ts, t.bad_frames, m)
        self.by_message = {"RADAR_TARGET": self.radar, "WHEEL_SPEED": self.wheel,
                           "IMU_ACCEL": self.imu, "V2V_IN": self.v2v, "DRIVER_HMI": self.hmi}
        # a received frame's ID straight to its input: one lookup a frame
        self.by_id = {codec.frame_id(n): ch for n, ch in self.by_message.items()}
        self.align = V2vAlignment(codec.modulo("V2V_IN", "SeqNr"))
        self.foreign = 0  # frames on the bus that are not ours to read
        self.tick = 0  # the receiver tick the next sample belongs to

    @property
    def channels(self) -> list[InputChannel]:
        return list(self.by_message.values())

    def on_frame(self, arbitration_id: int, data: bytes | bytearray, now: float) -> None:
        channel = self.by_id.get(arbitration_id)
        if channel is None:
            self.foreign += 1
            return
        try:
            rec = self.codec.decode(arbitration_id, data)
        except FrameError as err:
            channel.reject(err.reason)
            return
        problem = self._implausible(rec.value) or (
            self._spacing_jump(rec.value, now) if channel is self.radar else None)
        if problem:
            channel.reject("implausible")
            return
        if channel is self.v2v and not self.v2v.fresh(now):
            self.align.reset()
            self.pred.reset()
        if channel.accept(rec, now) and channel is self.v2v:
            seq = self.align.unwrap(rec.value.seq_nr)
            self.align.arrived(seq, self.tick)
            self.pred.place(seq, rec.value.input)

    def on_message(self, msg: can.Message, now: float) -> None:
        if msg.is_error_frame or msg.is_remote_frame:
            self.foreign += 1
            return
        self.on_frame(msg.arbitration_id, msg.data, now)

    def _spacing_jump(self, value: RadarTarget, now: float) -> str | None:
        prev = self.radar.value
        if prev is None or not (prev.target_valid and value.target_valid) \
                or now - self.radar.rx_time > self.radar.timeout:
            return None  # nothing to compare with, or a new target after a timeout
        expected = prev.spacing + prev.rel_speed * (now - self.radar.rx_time)
        if abs(value.spacing - expected) > self.cfg.limits.spacing_jump:
            return "spacing jump"
        return None

    def _implausible(self, value: Any) -> str | None:
        """Why a decoded value cannot be physical, by its type; None if it can be."""
        rule = PLAUSIBLE.get(type(value))
        return rule(self.cfg, value) if rule is not None else None


def _radar(cfg: VehicleConfig, v: RadarTarget) -> str | None:
    ok = not v.target_valid or 0.0 <= v.spacing <= cfg.limits.spacing_max
    return None if ok else "spacing"


def _wheel(cfg: VehicleConfig, v: WheelSpeed) -> str | None:
    return "speed" if abs(v.rear_axle_speed * cfg.wheel_radius) > cfg.limits.speed_max else None


def _imu(_cfg: VehicleConfig, v: ImuAccel) -> str | None:
    return "accel" if abs(v.long_accel) > ACCEL_PLAUSIBLE else None


def _v2v(cfg: VehicleConfig, v: V2vState) -> str | None:
    return "v2v" if v.speed > cfg.limits.speed_max or abs(v.accel) > ACCEL_PLAUSIBLE else None


# each input type's physical plausibility rule (frames without one, e.g. the HMI, pass)
PLAUSIBLE: dict[type, Callable[[VehicleConfig, Any], str | None]] = {
    RadarTarget: _radar, WheelSpeed: _wheel, ImuAccel: _imu, V2vState: _v2v}


def sample_inputs(inputs: Inputs, tick: int, missed: int, now: float,
                  internal_fault: Reason | None) -> Sample:
    """The freshest valid value of every input at ``now``, for tick ``tick``."""
    ego = inputs.radar.problem(now) or inputs.wheel.problem(now) or inputs.imu.problem(now)
    v2v_fresh = inputs.v2v.fresh(now)
    return Sample(
        tick=tick, missed=missed,
        radar=inputs.radar.value if inputs.radar.fresh(now) else None,
        wheel=inputs.wheel.value if inputs.wheel.fresh(now) else None,
        imu=inputs.imu.value if inputs.imu.fresh(now) else None,
        v2v=inputs.v2v.value if v2v_fresh else None,
        v2v_index=inputs.align.current(tick) if v2v_fresh else None,
        hmi=inputs.hmi.value if inputs.hmi.fresh(now) else None,
        ego_problem=ego, v2v_problem=inputs.v2v.problem(now), internal_fault=internal_fault,
    )


def stall_fault(cfg: VehicleConfig, missed: int) -> Reason | None:
    """A tick loop that missed the actuator's timeout has lost it: the drive-by-wire stopped
    taking our setpoints meanwhile and is in its own fallback."""
    if missed < cfg.timeouts.actuator:
        return None
    return Reason(Code.TICK_LOOP_STALLED,
                  f"tick loop stalled {missed} ticks ({missed * cfg.ts * 1000:.0f} ms, actuator "
                  f"timeout {cfg.timeouts.actuator * cfg.ts * 1000:.0f} ms)")
