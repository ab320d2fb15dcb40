"""Controller modes and the pure transition function.

    OFF -> STANDBY        inputs valid, waiting for the driver
    STANDBY -> CACC       engage request (edge) with V2V good; ACC_FALLBACK without V2V
    CACC -> ACC_FALLBACK  V2V stale or implausible, or another target (a cut-in or cut-out:
                          V2V describes the old predecessor)
    ACC_FALLBACK -> CACC  V2V good for ``return_ticks`` in a row (hysteresis), counted
                          afresh from a target change, and a cut-in's gap opened
    CACC/ACC -> SAFE_STOP own sensors lost, HMI lost, an internal fault, or a closing target
                          that even the envelope's braking cannot hold a gap to
    any -> OFF            brake pedal, disengage request, gas pedal override

SAFE_STOP never returns to CACC by itself: only the driver ends it (brake or disengage), and
engaging again needs a new engage request.
"""

from __future__ import annotations

from dataclasses import dataclass

from cacc.modes import Code, Mode, Reason


@dataclass(frozen=True, slots=True)
class Conditions:
    """What the mode logic looks at in one tick, derived from the sampled inputs."""

    ego_problem: Reason | None  # None: radar, wheel speed and IMU all valid
    v2v_problem: Reason | None  # None: V2V fresh and plausible
    hmi_ok: bool
    brake: bool
    gas_override: bool
    engage: bool  # rising edge of the engage request
    disengage: bool
    internal_fault: Reason | None
    v2v_good_ticks: int
    return_ticks: int
    target_change: Reason | None = None  # the radar's target is another vehicle this tick
    too_close: Reason | None = None  # the gap to the target cannot be held
    opening: bool = False  # ACC still opens the gap a cut-in left


def transition(mode: Mode, c: Conditions) -> tuple[Mode, Reason | None]:
    """The next mode and, when it changes, why."""
    if c.brake:
        return _to(mode, Mode.OFF, Reason(Code.BRAKE_PEDAL, "brake pedal"))
    if c.disengage:
        return _to(mode, Mode.OFF, Reason(Code.DRIVER_DISENGAGE, "driver disengage"))
    if c.gas_override and mode.engaged:
        return Mode.OFF, Reason(Code.GAS_OVERRIDE, "driver override (gas pedal)")
    problem = _not_ready(c)
    if mode is Mode.OFF:
        return ((Mode.STANDBY, Reason(Code.INPUTS_VALID, "inputs valid")) if problem is None
                else (mode, None))
    if mode is Mode.STANDBY:
        if problem is not None:
            return Mode.OFF, problem
        if c.engage:
            if c.v2v_problem is None:
                return Mode.CACC, Reason(Code.DRIVER_ENGAGE, "driver engage")
            return Mode.ACC_FALLBACK, Reason(Code.ENGAGE_WITHOUT_V2V,
                                             f"driver engage without V2V ({c.v2v_problem})")
        return mode, None
    if mode is Mode.SAFE_STOP:
        return mode, None
    # CACC or ACC_FALLBACK
    if problem is not None:
        return Mode.SAFE_STOP, problem
    if c.too_close is not None:
        return Mode.SAFE_STOP, c.too_close
    if mode is Mode.CACC and c.target_change is not None:
        return Mode.ACC_FALLBACK, c.target_change
    if mode is Mode.CACC and c.v2v_problem is not None:
        return Mode.ACC_FALLBACK, c.v2v_problem
    if mode is Mode.ACC_FALLBACK and c.v2v_problem is None and c.target_change is None \
            and not c.opening and c.v2v_good_ticks >= c.return_ticks:
        return Mode.CACC, Reason(Code.V2V_RESTORED, f"V2V good for {c.v2v_good_ticks} ticks")
    return mode, None


def _not_ready(c: Conditions) -> Reason | None:
    """Why the controller cannot act (internal fault, own sensors, HMI), or None."""
    if c.internal_fault is not None:
        return c.internal_fault
    if c.ego_problem is not None:
        return c.ego_problem
    return None if c.hmi_ok else Reason(Code.HMI_LOST, "HMI lost")


def _to(mode: Mode, target: Mode, reason: Reason) -> tuple[Mode, Reason | None]:
    return (target, reason) if mode is not target else (mode, None)
