"""Fault injection as scenario data: what goes wrong, where, when, and what must happen.

A scenario's ``faults:`` list names each fault's kind, the follower whose channel (or
process) it hits, its start and duration in scenario seconds, and the kind's parameters.
``expect:`` states the reaction the catalogue demands of the run: the mode sequence, how the
fault must be detected and within what bound, and the envelope (minimum spacing). The HIL
applies frame and radio faults (``cacc_hil.world.injector``); the bench applies process faults.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from .modes import Mode
from .schema import Checker, Field, between, non_negative, positive

# frame faults, on what the HIL sends to a follower (or, for ACC_SETPOINT, on the setpoints
# it receives before its drive-by-wire sees them)
FRAME_KINDS = ("drop", "delay", "duplicate", "reorder", "corrupt_crc", "counter_repeat",
               "counter_jump", "stuck", "offset", "out_of_range", "wrong_length")
BUS_KINDS = ("flood", "error_frames")  # extra traffic on the channel
RADIO_KINDS = ("v2v_loss", "v2v_latency")  # the V2V link to the follower
PROCESS_KINDS = ("sigstop", "sigkill", "sigterm")  # the follower's caccd
UNSUPPORTED_KINDS = ("bus_off",)  # listed in the catalogue with the reason
KINDS = FRAME_KINDS + BUS_KINDS + RADIO_KINDS + PROCESS_KINDS + UNSUPPORTED_KINDS
REACTIONS = ("mode", "dbw", "none")
SENT_FRAMES = ("RADAR_TARGET", "WHEEL_SPEED", "IMU_ACCEL", "DRIVER_HMI", "V2V_IN")

FAULT_SCHEMA: dict[str, Any] = {
    "kind": Field("str", choices=KINDS),
    "vehicle": Field("int", default=1, check=lambda v: None if v >= 1 else "must be >= 1"),
    "start": Field("float", check=non_negative),  # s, scenario time
    "duration": Field("float", default=0.0, check=non_negative),  # s; 0: one instant
    # our contract's frames, or a message the vehicle's profile maps (checked per vehicle)
    "frame": Field("str", nullable=True, default=None),
    "rate": Field("float", default=1.0, check=between(0.0, 1.0)),  # drop / loss probability
    "delay": Field("float", default=0.0, check=non_negative),  # s, delay / latency spike
    "signal": Field("str", nullable=True, default=None),  # field for stuck/offset/out_of_range
    "offset": Field("float", default=0.0),  # added to ``signal`` (offset kind)
    "step": Field("int", default=2, check=lambda v: None if v >= 2 else "must be >= 2"),
    "period": Field("float", default=0.001, check=positive),  # s between flood frames
    "reason": Field("str", nullable=True, default=None),  # why an unsupported kind is
}

EXPECT_SCHEMA: dict[str, Any] = {
    "reaction": Field("str", choices=REACTIONS),  # what detects the fault first
    "modes": Field("list"),  # vehicle's mode sequence over the whole run
    "within": Field("float", nullable=True, default=None, check=positive),  # s after start
    "min_spacing": Field("float", default=2.0, check=positive),  # m, never closer
    "text": Field("str"),  # the expected reaction, in words, for the table
    "stopped": Field("bool", default=False),  # the vehicle must end at standstill
    # ISO 15622's braking holds: -3.5 m/s^2 over 2 s, the braking jerk at speed over 1 s
    "iso_braking": Field("bool", default=False),
}


@dataclass(frozen=True)
class Fault:
    kind: str
    vehicle: int
    start: float
    duration: float
    frame: str | None = None
    rate: float = 1.0
    delay: float = 0.0
    signal: str | None = None
    offset: float = 0.0
    step: int = 2
    period: float = 0.001
    reason: str | None = None

    @property
    def end(self) -> float:
        return self.start + self.duration

    def active(self, t: float) -> bool:
        return self.start <= t < self.end if self.duration > 0 else False

    def describe(self) -> str:
        what = self.kind.replace("_", " ")
        on = f" {self.frame}" if self.frame else ""
        sig = f".{self.signal}" if self.signal else ""
        ms = f"{self.delay * 1000:g} ms"
        extra = {"drop": f" p={self.rate:g}" if self.rate < 1 else "", "delay": f" {ms}",
                 "v2v_latency": f" +{ms}", "v2v_loss": f" p={self.rate:g}",
                 "offset": f" {self.offset:+g}", "counter_jump": f" by {self.step}",
                 "flood": f" every {self.period * 1000:g} ms",
                 "error_frames": f" every {self.period * 1000:g} ms"}.get(self.kind, "")
        span = f" for {self.duration:g} s" if self.duration else ""
        return f"{what}{on}{sig}{extra}, vehicle {self.vehicle}, t = {self.start:g} s{span}"


@dataclass(frozen=True)
class Expectation:
    reaction: str
    modes: tuple[str, ...]
    within: float | None
    min_spacing: float
    text: str
    stopped: bool
    iso_braking: bool = False


VALUE_FIELDS = {"RADAR_TARGET": ("spacing", "rel_speed", "target_valid"),
                "WHEEL_SPEED": ("rear_axle_speed",), "IMU_ACCEL": ("long_accel",),
                "V2V_IN": ("speed", "accel", "input"),
                "DRIVER_HMI": ("engage_request", "disengage_request", "brake_pedal",
                               "gas_pedal")}
DBC_SIGNAL = {"spacing": "Spacing", "rel_speed": "RelSpeed", "rear_axle_speed": "RearAxleSpeed",
              "long_accel": "LongAccel", "speed": "Speed", "accel": "Accel", "input": "Input"}


CONTRACT_FRAMES = (*SENT_FRAMES, "ACC_SETPOINT")


def parse_faults(chk: Checker, doc: Any, followers: int,
                 frames_of: Callable[[int], tuple[str, ...]] | None = None
                 ) -> tuple[Fault, ...]:
    """The scenario's faults; ``frames_of(vehicle)``: the frames a fault on that vehicle
    may name (our contract's it receives, the setpoint, and the car's own messages its
    profile maps); a value fault (stuck, offset) names our contract's frame whatever the
    profile, since it changes the value before any frame carries it."""
    out = []
    for where, v in chk.walk_list(doc, FAULT_SCHEMA, "faults"):
        if v["kind"] is None or v["start"] is None:
            continue
        f = Fault(**v)
        if f.vehicle > followers:
            chk.problem(f"{where}.vehicle", f.vehicle, f"the scenario has {followers} followers")
        if f.kind in FRAME_KINDS and f.frame is None:
            chk.problem(f"{where}.frame", None, f"is required for kind {f.kind}")
        frames = frames_of(f.vehicle) if frames_of and f.vehicle <= followers \
            else CONTRACT_FRAMES
        # a value fault acts on the world's value, before any profile encodes it
        if f.frame is not None and f.frame not in frames and f.kind not in ("stuck", "offset"):
            chk.problem(f"{where}.frame", f.frame, f"must be one of {', '.join(frames)}")
        if f.kind in ("stuck", "offset", "out_of_range"):
            fields = VALUE_FIELDS.get(f.frame or "", ())
            if f.signal not in fields:
                chk.problem(f"{where}.signal", f.signal,
                            f"must be one of {', '.join(fields) or '(no frame given)'}")
            if f.kind == "out_of_range" and f.signal not in DBC_SIGNAL:
                chk.problem(f"{where}.signal", f.signal, "must be a scaled signal")
        if f.kind in ("delay", "v2v_latency") and f.delay <= 0:
            chk.problem(f"{where}.delay", f.delay, f"must be > 0 for kind {f.kind}")
        if f.frame == "ACC_SETPOINT" and f.kind not in ("drop", "corrupt_crc", "delay"):
            chk.problem(f"{where}.kind", f.kind, "ACC_SETPOINT faults: drop, corrupt_crc, delay")
        if f.kind in UNSUPPORTED_KINDS and not f.reason:
            chk.problem(f"{where}.reason", None, "say why this bus cannot have the fault")
        out.append(f)
    return tuple(out)


def parse_expect(chk: Checker, doc: Any) -> Expectation | None:
    if doc is None:
        return None
    v = chk.walk(doc, EXPECT_SCHEMA, "expect.")
    modes = v["modes"] or []
    bad = [m for m in modes if m not in Mode.__members__]
    if bad:
        chk.problem("expect.modes", bad, f"modes are {', '.join(Mode.__members__)}")
    if v["reaction"] in ("mode", "dbw") and v["within"] is None:
        chk.problem("expect.within", None, f"is required for reaction {v['reaction']}")
    if v["reaction"] is None or v["text"] is None:
        return None
    return Expectation(v["reaction"], tuple(modes), v["within"], v["min_spacing"], v["text"],
                       v["stopped"], v["iso_braking"])
