"""The daemon's tick: ``tick_in_place(ctx, state, sample) -> out``.

No I/O, no clock, no logging: the asyncio shell samples the inputs into a ``Sample``, calls
this, and publishes the result. It updates ``state`` in place rather than returning a new
one: the predictor's histories are ring buffers that a copy per tick would reallocate.
Everything else it decides is in the returned ``TickOutput``. Order inside a tick follows
sample -> conditions -> transition -> control.

Rules that keep the predictor's history true to what the actuator held:

* a missed slot (the loop woke after the next deadline) is recorded as the previous command,
  because the drive-by-wire kept applying it;
* on engaging, the history is reset to the measured acceleration: while disengaged the driver,
  not our setpoint, drove the actuator, and this makes the first command bumpless;
* a setpoint that failed to send is taken back (``unsend``) and the previous command recorded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from cacc.closing import cannot_hold
from cacc.config import VehicleConfig
from cacc.contract import DriverHmi, ImuAccel, RadarTarget, V2vState, WheelSpeed
from cacc.control import (
    Controller,
    ControllerState,
    Envelope,
    Law,
    StepInputs,
    control_step,
    engage,
)
from cacc.modes import Code, Mode, Reason

from .transitions import Conditions, transition

GAS_OVERRIDE = 5.0  # %, pedal travel that counts as the driver taking over
STANDSTILL = 0.05  # m/s


@dataclass(frozen=True)
class Context:
    cfg: VehicleConfig
    ctrl: Controller
    transition_env: Envelope  # jerk-limited CACC <-> ACC changes
    safe_stop_env: Envelope
    opening_env: Envelope  # ACC opening a cut-in's gap: ISO 15622's braking, jerk-limited


def make_context(cfg: VehicleConfig, ctrl: Controller) -> Context:
    lim = cfg.limits
    return Context(
        cfg=cfg, ctrl=ctrl,
        transition_env=Envelope(lim.accel_min, lim.accel_max, lim.transition_jerk * cfg.ts),
        safe_stop_env=Envelope(lim.accel_min, lim.accel_max, lim.safe_stop_jerk * cfg.ts),
        opening_env=Envelope(max(lim.open_decel, lim.accel_min), lim.accel_max,
                             lim.transition_jerk * cfg.ts),
    )


@dataclass(frozen=True, slots=True)
class Sample:
    """The freshest valid value of every input at this tick; None where there is none."""

    tick: int
    missed: int  # slots skipped since the previous tick
    radar: RadarTarget | None
    wheel: WheelSpeed | None
    imu: ImuAccel | None
    v2v: V2vState | None
    v2v_index: int | None  # predecessor tick number current at this tick
    hmi: DriverHmi | None
    ego_problem: Reason | None = None  # why radar/wheel/IMU is unusable, if it is
    v2v_problem: Reason | None = None
    internal_fault: Reason | None = None


@dataclass
class Faults:
    radar: bool = False
    wheel_speed: bool = False
    imu: bool = False
    v2v_stale: bool = False
    v2v_implausible: bool = False
    hmi: bool = False
    internal: bool = False


@dataclass(frozen=True, slots=True)
class TickOutput:
    mode: Mode
    command: float  # m/s^2, what the setpoint frame carries
    engaged: bool
    takeover: bool
    reason: Reason | None  # why the mode changed at this tick, if it did
    law: Law | None
    faults: Faults
    speed: float  # m/s, for the V2V frame
    accel: float  # m/s^2
    # speed and accel measured: without them the V2V frame would tell the follower a lie
    own_state_valid: bool = True
    # the radar's target became another vehicle at this tick: why, and the ID it had before
    target_change: Reason | None = None
    previous_target: int | None = None


@dataclass
class DaemonState:
    ctrl: ControllerState
    mode: Mode = Mode.OFF
    v2v_good_ticks: int = 0
    engage_level: bool = False
    blending: bool = False  # a jerk-limited CACC <-> ACC change is under way
    target_id: int | None = None  # the radar's newest valid target, and its spacing (m)
    target_spacing: float = 0.0
    stop_decel: float | None = None  # m/s^2 SAFE_STOP brakes at (None: limits.safe_stop_decel)
    opening: bool = False  # ACC opens the gap a cut-in left, inside ``opening_env``
    # m of the ACC's own spacing still missing that its reference tolerates: from a cut-in's
    # gap, or from CACC's shorter one on falling back
    gap_deficit: float = 0.0


def conditions(ctx: Context, st: DaemonState, s: Sample) -> tuple[Conditions, Faults]:
    faults = Faults(radar=s.radar is None, wheel_speed=s.wheel is None, imu=s.imu is None,
                    hmi=s.hmi is None, internal=s.internal_fault is not None)
    ego = s.ego_problem
    if ego is None and s.radar is not None and not s.radar.target_valid:
        ego, faults.radar = Reason(Code.RADAR_NO_TARGET, "radar has no target"), True
    if ego is None and (s.radar is None or s.wheel is None or s.imu is None):
        ego = Reason(Code.OWN_SENSOR_LOST, "own sensor lost")
    v2v = s.v2v_problem
    if v2v is None and (s.v2v is None or s.v2v_index is None):
        v2v = Reason(Code.V2V_LOST, "V2V lost")
    faults.v2v_stale = v2v is not None
    if v2v is None and s.radar is not None and s.wheel is not None and s.v2v is not None:
        radar_speed = s.wheel.rear_axle_speed * ctx.cfg.wheel_radius + s.radar.rel_speed
        if abs(s.v2v.speed - radar_speed) > ctx.cfg.speed_tolerance:
            v2v = Reason(Code.V2V_IMPLAUSIBLE, f"V2V implausible (V2V {s.v2v.speed:.2f} m/s, "
                                               f"radar {radar_speed:.2f} m/s)")
            faults.v2v_implausible = True
    change = target_change(st, s)
    hmi = s.hmi
    level = bool(hmi and hmi.engage_request)
    cond = Conditions(
        ego_problem=ego, v2v_problem=v2v, hmi_ok=hmi is not None,
        brake=bool(hmi and hmi.brake_pedal), gas_override=bool(hmi and
                                                                hmi.gas_pedal > GAS_OVERRIDE),
        engage=level and not st.engage_level, disengage=bool(hmi and hmi.disengage_request),
        internal_fault=s.internal_fault,
        v2v_good_ticks=0 if change else st.v2v_good_ticks + (v2v is None),
        return_ticks=ctx.cfg.return_delay_ticks, target_change=change,
        too_close=too_close(ctx, s) if st.mode.engaged else None, opening=st.opening,
    )
    return cond, faults


def target_change(st: DaemonState, s: Sample) -> Reason | None:
    """Another vehicle is the radar's target: nearer, a cut-in; farther, a cut-out."""
    r = s.radar
    if r is None or not r.target_valid or st.target_id is None or r.target_id == st.target_id:
        return None
    if r.spacing < st.target_spacing:
        return Reason(Code.TARGET_CUT_IN, f"cut-in: target {st.target_id} -> {r.target_id} "
                                          f"at {r.spacing:.1f} m (was {st.target_spacing:.1f} m)")
    return Reason(Code.TARGET_CUT_OUT, f"cut-out: target {st.target_id} -> {r.target_id} "
                                       f"at {r.spacing:.1f} m (was {st.target_spacing:.1f} m)")


def too_close(ctx: Context, s: Sample) -> Reason | None:
    """A closing target that ACC's braking (``limits.open_decel`` at the transition jerk,
    after the actuator's delay and lag) cannot keep ``limits.min_gap`` to."""
    r, w, a = s.radar, s.wheel, s.imu
    if r is None or not r.target_valid or w is None or a is None or r.rel_speed >= 0.0:
        return None
    cfg = ctx.cfg
    decel = ctx.opening_env.accel_min
    x = cannot_hold(r.spacing, -r.rel_speed, a.long_accel, decel, cfg.limits.transition_jerk,
                    cfg.limits.min_gap, cfg.ego.delay_ticks * cfg.ts + cfg.ego.tau)
    if x is None:
        return None
    return Reason(Code.TARGET_TOO_CLOSE,
                  f"target too close: {r.spacing:.1f} m closing at {-r.rel_speed:.1f} m/s, "
                  f"braking at {decel:g} m/s^2 needs {x:.1f} m")


def tick_in_place(ctx: Context, st: DaemonState, s: Sample) -> TickOutput:
    """Tick ``st`` forward by one sample, in place; what to publish is the return value."""
    for _ in range(s.missed):
        st.ctrl.hold_slot()
    cond, faults = conditions(ctx, st, s)
    st.engage_level = bool(s.hmi and s.hmi.engage_request)
    st.v2v_good_ticks = cond.v2v_good_ticks if cond.v2v_problem is None else 0
    previous_target = st.target_id
    if s.radar is not None and s.radar.target_valid:
        st.target_id, st.target_spacing = s.radar.target_id, s.radar.spacing
    before = st.mode
    mode, reason = transition(before, cond)
    if mode is Mode.SAFE_STOP and before is not Mode.SAFE_STOP:
        # a gap that cannot be held: brake at the envelope's limit, not the gentle stop
        too_close = reason is not None and reason.code is Code.TARGET_TOO_CLOSE
        st.stop_decel = ctx.cfg.limits.accel_min if too_close else None
    speed = s.wheel.rear_axle_speed * ctx.cfg.wheel_radius if s.wheel else 0.0
    accel = s.imu.long_accel if s.imu else 0.0
    if mode.engaged and not before.engaged:
        engage(st.ctrl, accel, ctx.transition_env)
    if {before, mode} == {Mode.CACC, Mode.ACC_FALLBACK}:
        st.blending = True
    shape_gap(ctx, st, before, mode, cond, s, speed)
    st.mode = mode

    law, command = command_of(ctx, st, s, mode, speed, accel)
    if not math.isfinite(command):  # control_step guarantees this; a last line of defence
        command = st.ctrl.command = 0.0
    return TickOutput(mode=mode, command=command, engaged=mode.engaged,
                          takeover=mode is Mode.SAFE_STOP, reason=reason, law=law,
                          faults=faults, speed=speed, accel=accel,
                          own_state_valid=s.wheel is not None and s.imu is not None,
                          target_change=cond.target_change, previous_target=previous_target)


def command_of(ctx: Context, st: DaemonState, s: Sample, mode: Mode, speed: float,
               accel: float) -> tuple[Law | None, float]:
    """The mode's law and this tick's command: CACC's predictor or ACC on the radar (their
    reference and envelope as a change, a fall-back or a cut-in left them), SAFE_STOP's
    hold, or none."""
    if mode in (Mode.CACC, Mode.ACC_FALLBACK):
        assert s.radar is not None
        law = Law.PREDICTOR if mode is Mode.CACC else Law.ACC
        use_v2v = law is Law.PREDICTOR and s.v2v is not None and s.v2v_index is not None
        pred_speed = s.v2v.speed if use_v2v and s.v2v else speed + s.radar.rel_speed
        spacing = s.radar.spacing
        if law is Law.ACC and st.gap_deficit > 0.0:
            spacing += open_gap(ctx, st, spacing, speed)
        x = StepInputs(
            spacing=spacing, speed=speed, pred_speed=pred_speed, accel=accel,
            pred_accel=s.v2v.accel if use_v2v and s.v2v else 0.0,
            pred_index=s.v2v_index if use_v2v and s.v2v_index is not None else 0, law=law,
            envelope=ctx.opening_env if st.opening
            else ctx.transition_env if st.blending else None,
        )
        previous = st.ctrl.command
        _, command = control_step(ctx.ctrl, st.ctrl, x)
        if st.blending and abs(command - previous) < ctx.transition_env.max_step * 0.5:
            st.blending = False
        if st.opening and st.gap_deficit <= 0.0:
            st.opening = False  # the gap is open: the ACC law's own reference and limits
        return law, command
    if mode is Mode.SAFE_STOP:
        target = st.stop_decel if st.stop_decel is not None else ctx.cfg.limits.safe_stop_decel
        _, command = control_step(ctx.ctrl, st.ctrl, StepInputs(
            0.0, speed, 0.0, accel, 0.0, 0, Law.HOLD, target, ctx.safe_stop_env))
        return Law.HOLD, command
    st.blending = False
    return None, 0.0


def shape_gap(ctx: Context, st: DaemonState, before: Mode, mode: Mode, cond: Conditions,
              s: Sample, speed: float) -> None:
    """Where ACC's spacing reference starts: on falling back (from CACC's shorter gap) and on
    a cut-in (from the gap the other car left), at the gap there is. After a cut-in, ACC
    also brakes within ISO 15622's envelope and CACC waits for the gap (``opening``)."""
    if mode is not Mode.ACC_FALLBACK:
        st.opening, st.gap_deficit = False, 0.0
        return
    cut_in = cond.target_change is not None and cond.target_change.code is Code.TARGET_CUT_IN
    if s.radar is not None and (cut_in or before is not Mode.ACC_FALLBACK):
        st.gap_deficit = max(0.0, acc_spacing(ctx, speed) - s.radar.spacing)
        st.opening = st.opening or (cut_in and st.gap_deficit > 0.0)


def acc_spacing(ctx: Context, speed: float) -> float:
    """m the ACC law keeps at ``speed``: r + h_acc v."""
    return ctx.ctrl.standstill + ctx.cfg.fallback.headway * speed


def open_gap(ctx: Context, st: DaemonState, spacing: float, speed: float) -> float:
    """m added to the measured spacing for the ACC law while it opens a cut-in's gap: the
    shortfall, shrinking at ``fallback.gap_opening`` m/s and never more than is missing,
    so that the law follows the new car at once and opens the gap gradually rather than
    braking for all of it (production ACCs shape their gap reference after a cut-in
    alike). Never more than the real shortfall: a car that pulls away closes it sooner."""
    missing = acc_spacing(ctx, speed) - spacing
    st.gap_deficit = max(0.0, min(st.gap_deficit - ctx.cfg.gap_opening * ctx.cfg.ts, missing))
    return st.gap_deficit


def unsend(st: DaemonState, previous: float) -> None:
    """The setpoint did not reach the bus: the actuator still holds ``previous``."""
    st.ctrl.ego.replace_newest(previous)
    st.ctrl.command = previous

