"""Simulated logs of a known actuator, for identification and its tests.

``write_result_logs``: the logs a simulated platoon run would have left on each follower's
channel (``cacc simulate --candump DIR``), with the scenario's actuators (``plant:``).

A test-track identification run: the drive-by-wire is commanded a sequence of acceleration
steps with a chirp on top, and the IMU records the response. Here the actuator is the
exact lag-plus-delay plant (``cacc.plant.ExactPlatoon``, one vehicle) with a chosen D, tau
and gain K, the IMU adds white noise and an extra quantisation on top of the DBC's, and
both are written as the bus would carry them (``Codec``, candump -L): ACC_SETPOINT every
tick while engaged, IMU_ACCEL at its DBC cycle.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import can
import numpy as np

from .contract import AccelSetpoint, Codec, ImuAccel, channel_name
from .modes import Mode
from .plant import ExactPlatoon
from .sim import SimResult, driver_ticks

STEP_LEVELS = (0.3, 1.5)  # m/s^2, the steps' size range; their sign alternates
STEP_HOLD = (1.0, 3.0)  # s a step is held, drawn uniformly
CHIRP = (0.4, 0.05, 0.01)  # m/s^2 amplitude, Hz at the start, Hz/s sweep
SPEED = 20.0  # m/s at the start: far from standstill, where the plant stops responding


@dataclass(frozen=True)
class Actuator:
    tau: float  # s
    delay: float  # s
    gain: float = 1.0


def excitation(duration: float, ts: float, rng: np.random.Generator) -> np.ndarray:
    """Steps of random size and hold, alternating in sign (the speed stays near where it
    started), plus a chirp: commands at every tick."""
    t = np.arange(0.0, duration, ts)
    u = np.zeros(t.size)
    level, until, sign = 0.0, 0.0, 1.0
    for k, tk in enumerate(t):
        if tk >= until:
            level = sign * float(rng.uniform(*STEP_LEVELS))
            until, sign = tk + float(rng.uniform(*STEP_HOLD)), -sign
        u[k] = level
    amp, f0, sweep = CHIRP
    return u + amp * np.sin(2 * np.pi * (f0 + sweep * t) * t)


def write_actuator_log(path: Path, act: Actuator, duration: float = 60.0, ts: float = 0.01,
                       noise: float = 0.03, quantum: float = 0.01, seed: int = 0,
                       commands: np.ndarray | None = None, channel: str = "vcan1",
                       engaged: bool = True, imu: bool = True) -> Path:
    """A candump -L log of ``act`` driven by ``commands`` (default: ``excitation``);
    ``engaged=False`` the setpoints of a controller that never engaged (the driver drove),
    ``imu=False`` a log without the IMU's frames."""
    codec = Codec()
    rng = np.random.default_rng(seed)
    u = excitation(duration, ts, rng) if commands is None else commands
    plant = ExactPlatoon([act.tau], [act.delay], ts)
    plant.set_state(np.zeros(1), np.array([SPEED]), np.zeros(1))
    imu_every = max(1, round(codec.cycle_time("IMU_ACCEL") / ts))
    t0 = 1_700_000_000.0  # a wall-clock origin, as a capture has
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = can.CanutilsLogWriter(str(path), channel=channel)
    try:
        for k, uk in enumerate(u):
            t = k * ts
            plant.advance_to(t)
            if imu and k % imu_every == 0:  # the state at the tick, before its command
                a = float(plant.state[0, 2]) + noise * float(rng.standard_normal())
                if quantum:
                    a = round(a / quantum) * quantum
                _write(writer, codec, "IMU_ACCEL", ImuAccel(a), k // imu_every, t0 + t)
            plant.command(0, t, act.gain * float(uk) if engaged else 0.0)
            sp = (AccelSetpoint(int(Mode.CACC), True, False, float(uk)) if engaged
                  else AccelSetpoint(int(Mode.STANDBY), False, False, 0.0))
            _write(writer, codec, "ACC_SETPOINT", sp, k, t0 + t + 0.0002)
    finally:
        writer.stop()
    return path


def _write(writer: can.CanutilsLogWriter, codec: Codec, name: str, value: object,
           counter: int, stamp: float) -> None:
    writer.on_message_received(codec.message(name, codec.encode(name, value, counter), stamp))


def write_result_logs(r: SimResult, out: Path, seed: int = 0) -> list[Path]:
    """One candump -L log per follower of a simulated run (``vcanN.log``, as the bench names
    them): its setpoints every tick, engaged while the scripted driver lets it drive, and
    its IMU at the DBC's cycle with the scenario's HIL accel noise and quantisation."""
    sc = r.scenario
    codec = Codec()
    rng = np.random.default_rng(seed)
    engage_k, brake_k = driver_ticks(sc)
    imu_every = max(1, round(codec.cycle_time("IMU_ACCEL") / sc.ts))
    noise, quantum = sc.hil.sensors.noise[2], sc.hil.sensors.quantum[2]
    t0 = 1_700_000_000.0
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for i in range(1, r.v.shape[1]):
        path = out / f"{channel_name(i)}.log"
        writer = can.CanutilsLogWriter(str(path), channel=channel_name(i))
        try:
            for k in range(r.t.size):
                t = t0 + float(r.t[k])
                if k % imu_every == 0:
                    a = float(r.a[k, i]) + noise * float(rng.standard_normal())
                    if quantum:
                        a = round(a / quantum) * quantum
                    _write(writer, codec, "IMU_ACCEL", ImuAccel(a), k // imu_every, t)
                engaged = k >= engage_k and (brake_k is None or k < brake_k)
                sp = (AccelSetpoint(int(Mode.CACC), True, False, float(r.u[k, i])) if engaged
                      else AccelSetpoint(int(Mode.STANDBY), False, False, 0.0))
                _write(writer, codec, "ACC_SETPOINT", sp, k, t + 0.0002)
        finally:
            writer.stop()
        paths.append(path)
    return paths
