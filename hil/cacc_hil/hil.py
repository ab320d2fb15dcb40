"""The HIL process: N vehicles' longitudinal dynamics in real time on their own CAN buses.

Vehicle i >= 1 has its own channel. On it the HIL publishes, at their DBC cycle times, the
radar (spacing to vehicle i-1, relative speed), wheel speed and IMU frames and the driver's
HMI frame; it reads the vehicle's setpoints through the drive-by-wire emulation, which feeds
the delay line D_i in front of the plant (dy1)-(dy3), stepped at the scenario's plant step.
The V2V radio carries vehicle i-1's V2V_OUT (the leader's is generated here) to channel i.

The scenario clock starts once every daemon reports STANDBY; until then the vehicles stand
still in their initial state. Stdout carries one ``event=...`` line per phase for the
orchestrator.
"""

from __future__ import annotations

import asyncio
import gc
import json
import logging
import signal
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import can
import numpy as np

from cacc.contract import Codec, DriverHmi, ImuAccel, RadarTarget, V2vState, WheelSpeed
from cacc.errors import FrameError
from cacc.plant import DelayLine, Platoon
from cacc.scenario import Scenario
from cacc.sim import initial_positions
from caccd import logs
from caccd.modes import Mode
from caccd.service import drain
from caccd.stats import TickStats
from caccd.ticker import TimerFd, next_boundary

from .dbw import DriveByWire
from .injector import Injector
from .radio import V2vRadio

ENGAGE_PRESS = 0.3  # s the driver holds the engage button
DRIVER_BRAKE = -3.0  # m/s^2 when the scripted driver brakes
STALL_REPORT = 15  # steps missed at once that are worth a line on stdout


def say(event: str, **fields: Any) -> None:
    print(logs.line(event=event, **fields), flush=True)


class Hil:
    def __init__(self, sc: Scenario, buses: list[can.BusABC], out: Path | None = None,
                 clock: Callable[[], float] | None = None, time_scale: float = 1.0) -> None:
        if len(buses) != len(sc.followers):
            raise ValueError(f"{len(sc.followers)} followers need as many buses, "
                             f"got {len(buses)}")
        self.sc, self.buses, self.out = sc, buses, out
        self.time_scale = time_scale  # wall seconds per scenario second (see caccd --time-scale)
        self.clock = clock or (time.monotonic if time_scale == 1.0
                               else lambda: time.monotonic() / time_scale)
        self.codec = Codec()
        cfgs = [f.config for f in sc.followers]
        self.n = len(cfgs) + 1
        self.dt = sc.plant_step
        self.plant = Platoon([sc.leader.tau] + [c.ego.tau for c in cfgs], self.dt, 1)
        self.v0 = np.array([sc.leader.speed] + [f.speed for f in sc.followers])
        self.plant.set_state(initial_positions(sc), self.v0, np.zeros(self.n))
        self.lengths = np.array([sc.leader.length] + [c.length for c in cfgs])
        self.radius = [c.wheel_radius for c in cfgs]
        steps = sc.steps_per_tick
        delays = [sc.leader.delay_ticks] + [c.ego.delay_ticks for c in cfgs]
        self.delay_lines = [DelayLine(d * steps) for d in delays]
        h = sc.hil
        self.dbw = [DriveByWire(self.codec, h.setpoint_timeout, h.coast_time, h.fallback_decel)
                    for _ in cfgs]
        self.rng = np.random.default_rng(h.seed)
        self.radios = [V2vRadio(c.comm_delay_ticks * c.ts, h.v2v_loss, h.v2v_jitter, self.rng)
                       for c in cfgs]
        # its own generator: faults never shift the noise and loss draws of a run
        self.injector = Injector(sc.faults, self.codec, np.random.default_rng(h.seed + 1))
        self.period = {name: max(1, round(self.codec.cycle_time(name) / self.dt))
                       for name in ("RADAR_TARGET", "WHEEL_SPEED", "IMU_ACCEL", "DRIVER_HMI")}
        self.modes: list[int | None] = [None] * len(cfgs)
        self.v2v_ok = [False] * len(cfgs)
        self.mode_changes: list[tuple[float, int, str]] = []
        self.counters: dict[tuple[int, str], int] = {}
        self.sent = [0] * len(cfgs)
        self.received = [0] * len(cfgs)
        self.bad = [0] * len(cfgs)
        self.send_errors = [0] * len(cfgs)
        self.w = 0  # plant steps since the HIL started (publishing cadence)
        self.m = 0  # plant steps since the scenario started
        self.running = False
        self.complete = False
        self.t_start = 0.0  # monotonic time of scenario t = 0
        self.leader_seq = 0
        self.stats = TickStats(window=100_000)
        self.deadline_k = -1
        self.timer: TimerFd | None = None
        self.timer_start = 0.0
        self.failed = False
        self._gc_ms = 0.0
        self._gc_t0 = 0.0
        self._stop = asyncio.Event()
        self._last_progress = -1
        ticks = sc.ticks
        self.rec = {k: np.full((ticks, self.n), np.nan) for k in ("x", "v", "a", "u")}

    # -- bus -----------------------------------------------------------------------------------

    def _send(self, i: int, name: str, value: object) -> None:
        key = (i, name)
        c = self.counters.get(key, 0)
        self.counters[key] = c + 1
        inj, t = self.injector, self.scenario_time()
        if inj.faults:
            value = inj.value(i, name, value, t)
            c = inj.counter(i, name, c, t)
        data = self.codec.encode(name, value, c)
        if inj.faults:
            data = inj.payload(i, name, data, t)
        msg = can.Message(arbitration_id=self.codec.frame_id(name), is_extended_id=False,
                          data=data)
        for m in inj.route(i, name, msg, t) if inj.faults else (msg,):
            self._put(i, m)

    def _put(self, i: int, msg: can.Message) -> None:
        try:
            self.buses[i].send(msg, timeout=0)
            self.sent[i] += 1
        except (can.CanError, OSError):
            self.send_errors[i] += 1

    def on_message(self, i: int, msg: can.Message) -> None:
        now = self.clock()
        self.received[i] += 1
        name = self.codec.name_of(msg.arbitration_id)
        if name == "ACC_SETPOINT":
            data: bytes | None = bytes(msg.data)
            if self.injector.faults:
                data = self.injector.setpoint(i, bytes(msg.data), self.scenario_time())
            if data is not None:
                self.dbw[i].on_setpoint(msg.arbitration_id, data, now)
            return
        try:
            rec = self.codec.decode(msg.arbitration_id, msg.data)
        except FrameError:
            self.bad[i] += 1
            return
        if name == "V2V_OUT" and i + 1 < len(self.radios):
            self.radios[i + 1].submit(rec.value, now, *self.injector.radio(
                i + 1, self.scenario_time()))
        elif name == "CACC_STATUS":
            self.v2v_ok[i] = not (rec.value.fault_v2v_stale or rec.value.fault_v2v_implausible)
            mode = rec.value.mode
            if mode != self.modes[i]:
                self.mode_changes.append((self.scenario_time(), i + 1, Mode(mode).name))
            self.modes[i] = mode

    def _gc_watch(self, phase: str, _info: dict[str, int]) -> None:
        if phase == "start":
            self._gc_t0 = time.perf_counter()
        else:
            self._gc_ms += (time.perf_counter() - self._gc_t0) * 1000

    def drain(self) -> None:
        """Read what is waiting on every bus before stepping (as the daemon's tick does)."""
        for i, bus in enumerate(self.buses):
            drain(bus, self._listener(i))

    def _listener(self, i: int) -> Callable[[can.Message], None]:
        def listen(msg: can.Message) -> None:
            self.on_message(i, msg)

        return listen

    def scenario_time(self) -> float:
        return self.m * self.dt if self.running or self.complete else 0.0

    # -- sensors -------------------------------------------------------------------------------

    def _sense(self, value: float, which: int) -> float:
        s = self.sc.hil.sensors
        if s.noise[which]:
            value += s.noise[which] * float(self.rng.standard_normal())
        value += s.bias[which]
        if s.quantum[which]:
            value = round(value / s.quantum[which]) * s.quantum[which]
        return value

    def publish_sensors(self) -> None:
        st = self.plant.state
        w = self.w
        for i in range(1, self.n):
            j = i - 1
            if w % self.period["RADAR_TARGET"] == 0:
                spacing = st[i - 1, 0] - st[i, 0] - self.lengths[i - 1]
                self._send(j, "RADAR_TARGET", RadarTarget(
                    True, self._sense(spacing, 0), self._sense(st[i - 1, 1] - st[i, 1], 1)))
            if w % self.period["WHEEL_SPEED"] == 0:
                self._send(j, "WHEEL_SPEED",
                           WheelSpeed(self._sense(st[i, 1], 1) / self.radius[j]))
            if w % self.period["IMU_ACCEL"] == 0:
                self._send(j, "IMU_ACCEL", ImuAccel(self._sense(st[i, 2], 2)))
            if w % self.period["DRIVER_HMI"] == 0:
                self._send(j, "DRIVER_HMI", self.driver())

    def driver(self) -> DriverHmi:
        if not self.running:
            return DriverHmi(False, False, False, 0.0)
        t = self.m * self.dt
        engage_t = self.sc.engage_tick * self.sc.ts
        brake = self.sc.brake_tick is not None and t >= self.sc.brake_tick * self.sc.ts
        return DriverHmi(engage_t <= t < engage_t + ENGAGE_PRESS, False, brake, 0.0)

    # -- one plant step --------------------------------------------------------------------------

    def step(self) -> None:
        now = self.clock()
        spt = self.sc.steps_per_tick
        if self.w % spt == 0:
            st = self.plant.state
            k = self.m // spt
            u0 = float(self.sc.leader.commands[min(k, self.sc.ticks - 1)]) if self.running \
                else 0.0
            self.radios[0].submit(V2vState(self.leader_seq % 256, max(float(st[0, 1]), 0.0),
                                           float(st[0, 2]), u0), now,
                                  *self.injector.radio(0, self.scenario_time()))
            self.leader_seq += 1
        self.publish_sensors()
        for i, radio in enumerate(self.radios):
            for v in radio.due(now):
                self._send(i, "V2V_IN", v)
        if self.injector.faults:
            t = self.scenario_time()
            for i in range(self.n - 1):
                for m in self.injector.due(i, t):
                    self._put(i, m)
        if not self.running:
            self.w += 1
            return
        k, sub = divmod(self.m, spt)
        st = self.plant.state
        u = np.empty(self.n)
        u[0] = self.sc.leader.commands[min(k, self.sc.ticks - 1)]
        brake = self.driver().brake_pedal
        for i in range(1, self.n):
            u[i] = self.dbw[i - 1].output(now, DRIVER_BRAKE if brake else 0.0, st[i, 1])
        if sub == 0 and k < self.sc.ticks:
            self.rec["x"][k], self.rec["v"][k], self.rec["a"][k] = st[:, 0], st[:, 1], st[:, 2]
            self.rec["u"][k] = u
        applied = np.array([line.push(float(x)) for line, x in zip(self.delay_lines, u,
                                                                     strict=True)])
        self.plant.advance(applied, 1)
        self.m += 1
        self.w += 1
        if self.m // spt >= self.sc.ticks and not self.complete:
            self.complete = True
            say("complete", t=f"{self.m * self.dt:.2f}")
        second = int(self.m * self.dt)
        if second != self._last_progress:
            self._last_progress = second
            say("progress", t=second, duration=f"{self.sc.duration:g}")

    def on_timer(self) -> None:
        assert self.timer is not None
        passed = self.timer.read()
        if not passed:
            return
        woke = self.clock()
        self.deadline_k += passed
        lateness = woke - (self.timer.start / self.time_scale + self.deadline_k * self.dt)
        self.drain()
        for _ in range(passed):  # catch up: the plant keeps wall-clock time
            self.step()
        if not self.running and not self.complete:
            self._check_start(woke)
        self.stats.record(lateness, self.clock() - woke, passed - 1)
        if passed > STALL_REPORT:
            say("stall", t=f"{self.m * self.dt:.3f}", steps=passed - 1,
                gc_ms=f"{self._gc_ms:.1f}")
        self._gc_ms = 0.0

    def _check_start(self, now: float) -> None:
        """Start once every daemon waits in STANDBY with V2V flowing, so all engage alike."""
        if all(m == Mode.STANDBY for m in self.modes) and all(self.v2v_ok):
            self.running = True
            self.t_start = now
            say("started", wall=f"{time.time():.3f}")
        elif now - self.timer_start > self.sc.hil.start_timeout:
            waiting = [i + 1 for i, (m, v) in enumerate(zip(self.modes, self.v2v_ok,
                                                             strict=True))
                       if m != Mode.STANDBY or not v]
            say("error", reason=f"vehicles {waiting} not in STANDBY with V2V after "
                f"{self.sc.hil.start_timeout:g} s")
            self.failed = True
            self._stop.set()

    # -- lifecycle ---------------------------------------------------------------------------

    async def run(self) -> int:
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGTERM, signal.SIGINT):
            loop.add_signal_handler(sig, self._stop.set)
        notifiers = [can.Notifier(bus, [self._listener(i)], loop=loop)
                     for i, bus in enumerate(self.buses)]
        # a full collection over everything loaded at start-up stalls a loop for ~0.2 s:
        # do it once now and keep those objects out of every later collection
        gc.collect()
        gc.freeze()
        gc.callbacks.append(self._gc_watch)
        self.timer = TimerFd()
        period = self.dt * self.time_scale  # wall seconds
        self.timer.arm(next_boundary(period) + 10 * period, period)
        self.timer_start = self.clock()
        loop.add_reader(self.timer.fileno(), self.on_timer)
        say("waiting", vehicles=self.n - 1, plant_step=self.dt)
        try:
            await self._stop.wait()
        finally:
            gc.callbacks.remove(self._gc_watch)
            loop.remove_reader(self.timer.fileno())
            self.timer.close()
            for n in notifiers:
                n.stop(timeout=0.2)
            if self.out is not None:
                self.write(self.out)
        return 1 if self.failed else 0

    def summary(self) -> dict[str, Any]:
        s = self.stats.summary()
        return {
            "scenario": self.sc.name, "complete": self.complete,
            "duration": self.sc.duration, "plant_step": self.dt,
            "deadline": {"steps": s.ticks, "overruns": s.overruns,
                         "longest_stall_steps": s.longest_stall, **s.as_ms()},
            "frames": [{"vehicle": i + 1, "sent": self.sent[i], "received": self.received[i],
                        "undecodable": self.bad[i], "send_errors": self.send_errors[i],
                        "v2v_in_submitted": self.radios[i].submitted,
                        "v2v_in_lost": self.radios[i].lost,
                        "setpoints": self.dbw[i].counts} for i in range(self.n - 1)],
            "dbw_events": [{"vehicle": i + 1, "t": round(t - self.t_start, 3), "event": e}
                           for i, d in enumerate(self.dbw) for t, e in d.events],
            "mode_changes": [{"t": round(t, 3), "vehicle": v, "mode": m}
                             for t, v, m in self.mode_changes],
            "faults": self.injector.summary(),
        }

    def write(self, out: Path) -> None:
        out.mkdir(parents=True, exist_ok=True)
        ticks = self.sc.ticks
        t = np.arange(ticks) * self.sc.ts
        x = self.rec["x"]
        s = np.full_like(x, np.nan)
        s[:, 1:] = x[:, :-1] - x[:, 1:] - self.lengths[:-1]
        np.savez(out / "hil_trajectories.npz", t=t, x=x, v=self.rec["v"], a=self.rec["a"],
                 u=self.rec["u"], s=s)
        (out / "hil.json").write_text(json.dumps(self.summary(), indent=2) + "\n")


def open_buses(interface: str, channels: list[str], codec: Codec) -> list[can.BusABC]:
    ids = [codec.frame_id(n) for n in {*codec.received_by("DBW"), *codec.received_by(
        "V2V_RADIO")}]
    filters = [{"can_id": i, "can_mask": 0x7FF, "extended": False} for i in ids]
    return [can.Bus(interface=interface, channel=ch, can_filters=filters) for ch in channels]


def run_hil(sc: Scenario, interface: str, channels: list[str], out: Path | None,
            time_scale: float = 1.0) -> int:
    logging.getLogger("can").setLevel(logging.ERROR)
    buses = open_buses(interface, channels, Codec())
    try:
        hil = Hil(sc, buses, out, time_scale=time_scale)
        return asyncio.run(hil.run())
    finally:
        for b in buses:
            b.shutdown()
        sys.stdout.flush()
