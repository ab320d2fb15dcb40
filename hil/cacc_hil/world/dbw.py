"""The drive-by-wire actuator ECU, as the HIL emulates it for each follower.

It checks every setpoint frame as a real actuator ECU would: CRC, alive counter (repeated,
lost, behind the newest), freshness.
While engaged it applies the newest valid setpoint. When setpoints stop arriving, arrive
corrupted ``bad_limit`` times in a row, or only repeat their counter, it falls back to its
own safe behaviour: coast (zero command) for ``coast_time``, then brake at ``fallback_decel``
until standstill. The fallback is latched until the controller sends a valid disengaged
setpoint, acknowledging it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum, StrEnum

from cacc.contract import Codec, check_counter
from cacc.errors import FrameError

SetpointReader = Callable[[int, bytes], tuple[int | None, bool, float]]

BAD_LIMIT = 3  # consecutive invalid setpoints that count as a lost controller
DEADLINE_MARGIN = 1e-6  # s past a deadline: "stale" is strictly older than the timeout


class DbwState(Enum):
    DRIVER = "driver"  # not engaged: the driver's command
    ENGAGED = "engaged"
    COAST = "fallback coast"
    BRAKE = "fallback brake"


class DbwEvent(StrEnum):
    """What the drive-by-wire did, as a code beside the sentence: the catalogue, the
    acceptance checks and the tests read these, never the text."""

    ENGAGED = "ENGAGED"
    DISENGAGED = "DISENGAGED"  # by the controller's disengaged setpoint
    FALLBACK_STALE = "FALLBACK_STALE"  # no fresh setpoint within the timeout
    FALLBACK_INVALID = "FALLBACK_INVALID"  # BAD_LIMIT invalid setpoints in a row
    FALLBACK_BRAKING = "FALLBACK_BRAKING"  # the coast is over
    FALLBACK_ACKNOWLEDGED = "FALLBACK_ACKNOWLEDGED"  # by a disengaged setpoint


FALLBACKS = frozenset({DbwEvent.FALLBACK_STALE, DbwEvent.FALLBACK_INVALID})  # how one starts
FALLBACK_EVENTS = FALLBACKS | {DbwEvent.FALLBACK_BRAKING, DbwEvent.FALLBACK_ACKNOWLEDGED}
# the drive-by-wire reacted to a lost or disengaging controller
REACTIONS = FALLBACK_EVENTS | {DbwEvent.DISENGAGED}


def contract_setpoints(codec: Codec) -> tuple[SetpointReader, int]:
    """Our ACC_SETPOINT read as a drive-by-wire reads any setpoint: (counter, engaged, m/s^2),
    and the counter's cycle."""
    def read(frame_id: int, data: bytes) -> tuple[int | None, bool, float]:
        rec = codec.decode(frame_id, data)
        return rec.counter, rec.value.engaged, rec.value.accel_cmd

    return read, codec.counter_modulo


@dataclass
class DriveByWire:
    read: SetpointReader  # payload -> (counter, engaged, m/s^2); FrameError if unusable
    modulo: int  # the setpoint's counter cycle
    timeout: float  # s
    coast_time: float  # s
    fallback_decel: float  # m/s^2
    state: DbwState = DbwState.DRIVER
    command: float = 0.0  # newest valid engaged setpoint, m/s^2
    rx_time: float = float("-inf")
    counter: int | None = None
    consecutive_bad: int = 0
    fallback_since: float = 0.0
    counts: dict[str, int] = field(default_factory=dict)
    events: list[tuple[float, DbwEvent, str]] = field(default_factory=list)

    def _count(self, key: str) -> None:
        self.counts[key] = self.counts.get(key, 0) + 1

    def on_setpoint(self, frame_id: int, data: bytes, now: float) -> None:
        try:
            counter, engaged, accel_cmd = self.read(frame_id, data)
        except FrameError as err:
            self._count(err.reason)
            self.consecutive_bad += 1
            return
        self.consecutive_bad = 0
        self._count("valid")
        if self.counter is not None and counter is not None:
            # behind the newest within the timeout: an older frame delivered late (on vcan two
            # CPUs' backlogs can swap a sender's frames), never applied over a newer one
            seq = check_counter(counter, self.counter, self.modulo,
                                now - self.rx_time <= self.timeout)
            if seq.stale:
                self._count(seq.stale)
                return  # no new data: not fresh
            if seq.lost:
                self.counts["lost"] = self.counts.get("lost", 0) + seq.lost
        self.counter = counter
        self.rx_time = now
        if self.state in (DbwState.COAST, DbwState.BRAKE):
            if not engaged:
                self._event(now, DbwEvent.FALLBACK_ACKNOWLEDGED,
                            "controller acknowledged fallback (disengaged setpoint)")
                self.state = DbwState.DRIVER
            return
        if engaged:
            if self.state is DbwState.DRIVER:
                self._event(now, DbwEvent.ENGAGED, "engaged")
            self.state = DbwState.ENGAGED
            self.command = accel_cmd
        elif self.state is DbwState.ENGAGED:
            self._event(now, DbwEvent.DISENGAGED, "disengaged by controller")
            self.state = DbwState.DRIVER

    def next_deadline(self) -> float:
        """When the output next changes by itself if no setpoint arrives: a stale setpoint
        starts the fallback, the end of the coast starts the braking; inf otherwise."""
        if self.state is DbwState.ENGAGED:
            return self.rx_time + self.timeout + DEADLINE_MARGIN
        if self.state is DbwState.COAST:
            return self.fallback_since + self.coast_time + DEADLINE_MARGIN
        return math.inf

    def output(self, now: float, driver: float, speed: float) -> float:
        """The command the actuator applies now (before its delay line)."""
        if self.state is DbwState.ENGAGED:
            if now - self.rx_time > self.timeout:
                self._fallback(now, DbwEvent.FALLBACK_STALE,
                               f"setpoint stale ({(now - self.rx_time) * 1000:.0f} ms)")
            elif self.consecutive_bad >= BAD_LIMIT:
                self._fallback(now, DbwEvent.FALLBACK_INVALID,
                               f"{self.consecutive_bad} invalid setpoints in a row")
            else:
                return self.command
        if self.state is DbwState.COAST:
            if now - self.fallback_since < self.coast_time:
                return 0.0
            self.state = DbwState.BRAKE
            self._event(now, DbwEvent.FALLBACK_BRAKING, "fallback: braking")
        if self.state is DbwState.BRAKE:
            return self.fallback_decel if speed > 0.0 else 0.0
        return driver

    def _fallback(self, now: float, code: DbwEvent, why: str) -> None:
        self.state = DbwState.COAST
        self.fallback_since = now
        self._event(now, code, f"fallback: {why}")

    def _event(self, now: float, code: DbwEvent, text: str) -> None:
        self.events.append((now, code, text))
