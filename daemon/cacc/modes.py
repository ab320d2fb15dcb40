"""The controller's modes and the codes of why they change: the vocabulary the daemon
speaks on the bus and in its log, and the bench, the fault catalogue and the acceptance
checks read.

``Mode``'s values are the DBC's ``Mode`` value table (``Codec`` checks them when it loads).
Every reason for a mode change is a ``Reason``: a stable ``Code`` beside the sentence for
people. Code that judges a run reads the code; the text may be reworded freely.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum, StrEnum


class Mode(IntEnum):  # values are the DBC's Mode value table
    OFF = 0
    STANDBY = 1
    CACC = 2
    ACC_FALLBACK = 3
    SAFE_STOP = 4

    @property
    def engaged(self) -> bool:
        return self in (Mode.CACC, Mode.ACC_FALLBACK, Mode.SAFE_STOP)


class Code(StrEnum):
    """Why the mode changed (openpilot's ``EventName``): the driver, an input's state, or
    the daemon itself. Values equal names: they are what the log line's ``code=`` says."""

    # the driver
    BRAKE_PEDAL = "BRAKE_PEDAL"
    DRIVER_DISENGAGE = "DRIVER_DISENGAGE"
    GAS_OVERRIDE = "GAS_OVERRIDE"
    DRIVER_ENGAGE = "DRIVER_ENGAGE"
    ENGAGE_WITHOUT_V2V = "ENGAGE_WITHOUT_V2V"
    # the inputs
    INPUTS_VALID = "INPUTS_VALID"
    RADAR_NEVER_RECEIVED = "RADAR_NEVER_RECEIVED"
    RADAR_INVALID = "RADAR_INVALID"
    RADAR_TIMEOUT = "RADAR_TIMEOUT"
    RADAR_NO_TARGET = "RADAR_NO_TARGET"
    WHEEL_SPEED_NEVER_RECEIVED = "WHEEL_SPEED_NEVER_RECEIVED"
    WHEEL_SPEED_INVALID = "WHEEL_SPEED_INVALID"
    WHEEL_SPEED_TIMEOUT = "WHEEL_SPEED_TIMEOUT"
    IMU_NEVER_RECEIVED = "IMU_NEVER_RECEIVED"
    IMU_INVALID = "IMU_INVALID"
    IMU_TIMEOUT = "IMU_TIMEOUT"
    OWN_SENSOR_LOST = "OWN_SENSOR_LOST"
    HMI_NEVER_RECEIVED = "HMI_NEVER_RECEIVED"
    HMI_INVALID = "HMI_INVALID"
    HMI_TIMEOUT = "HMI_TIMEOUT"
    HMI_LOST = "HMI_LOST"
    V2V_NEVER_RECEIVED = "V2V_NEVER_RECEIVED"
    V2V_INVALID = "V2V_INVALID"
    V2V_TIMEOUT = "V2V_TIMEOUT"
    V2V_LOST = "V2V_LOST"
    V2V_IMPLAUSIBLE = "V2V_IMPLAUSIBLE"
    V2V_RESTORED = "V2V_RESTORED"
    # the vehicle ahead: another target is a change of traffic, not a fault
    TARGET_CUT_IN = "TARGET_CUT_IN"  # a nearer vehicle became the target
    TARGET_CUT_OUT = "TARGET_CUT_OUT"  # the target left; the one ahead of it is the target
    TARGET_TOO_CLOSE = "TARGET_TOO_CLOSE"  # even the envelope's braking cannot keep the gap
    # the daemon itself
    TICK_LOOP_STALLED = "TICK_LOOP_STALLED"
    LISTENER_ERRORS = "LISTENER_ERRORS"
    BUS_RECEIVE_FAILED = "BUS_RECEIVE_FAILED"  # the daemon stops (no mode change is sent)


# the input each code is about (None: the driver's doing, or not one input's)
INPUT_OF: dict[Code, str] = {
    **{c: "radar" for c in (Code.RADAR_NEVER_RECEIVED, Code.RADAR_INVALID,
                            Code.RADAR_TIMEOUT, Code.RADAR_NO_TARGET)},
    **{c: "wheel speed" for c in (Code.WHEEL_SPEED_NEVER_RECEIVED, Code.WHEEL_SPEED_INVALID,
                                  Code.WHEEL_SPEED_TIMEOUT)},
    **{c: "IMU" for c in (Code.IMU_NEVER_RECEIVED, Code.IMU_INVALID, Code.IMU_TIMEOUT)},
    **{c: "HMI" for c in (Code.HMI_NEVER_RECEIVED, Code.HMI_INVALID, Code.HMI_TIMEOUT,
                          Code.HMI_LOST)},
    **{c: "V2V" for c in (Code.V2V_NEVER_RECEIVED, Code.V2V_INVALID, Code.V2V_TIMEOUT,
                          Code.V2V_LOST, Code.V2V_IMPLAUSIBLE)},
    Code.TICK_LOOP_STALLED: "tick loop",
}
TIMEOUTS = frozenset({Code.RADAR_TIMEOUT, Code.WHEEL_SPEED_TIMEOUT, Code.IMU_TIMEOUT,
                      Code.HMI_TIMEOUT, Code.V2V_TIMEOUT})

# an input channel's name -> the codes of its three states: never received, invalid, timeout
CHANNEL_CODES: dict[str, tuple[Code, Code, Code]] = {
    "radar": (Code.RADAR_NEVER_RECEIVED, Code.RADAR_INVALID, Code.RADAR_TIMEOUT),
    "wheel speed": (Code.WHEEL_SPEED_NEVER_RECEIVED, Code.WHEEL_SPEED_INVALID,
                    Code.WHEEL_SPEED_TIMEOUT),
    "IMU": (Code.IMU_NEVER_RECEIVED, Code.IMU_INVALID, Code.IMU_TIMEOUT),
    "HMI": (Code.HMI_NEVER_RECEIVED, Code.HMI_INVALID, Code.HMI_TIMEOUT),
    "V2V": (Code.V2V_NEVER_RECEIVED, Code.V2V_INVALID, Code.V2V_TIMEOUT),
}


@dataclass(frozen=True, slots=True)
class Reason:
    """A code for programs and a sentence for people."""

    code: Code
    text: str

    def __str__(self) -> str:
        return self.text
