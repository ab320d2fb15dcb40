"""The HIL process: N vehicles' longitudinal dynamics in real time on their own CAN buses.

Vehicle i >= 1 has its own channel. On it the HIL publishes, at their DBC cycle times, the
radar (spacing to vehicle i-1, relative speed), wheel speed and IMU frames and the driver's
HMI frame; it reads the vehicle's setpoints through the drive-by-wire emulation, whose
command acts on the plant (dy1)-(dy3) after the input delay D_i. The V2V radio carries
vehicle i-1's V2V_OUT (the leader's is generated here) to channel i.

Event-driven and exact: the plant (``cacc.plant.ExactPlatoon``) is integrated in closed form
from one input change to the next, and the process sleeps on a one-shot timerfd until
something falls due: a publication slot, a V2V delivery, a drive-by-wire deadline (stale
setpoint, end of the coast), a driver action or a fault's frame. Nothing runs every
millisecond.

Publication slots lie on the daemons' tick grid (multiples of Ts of the monotonic clock, as
``caccd`` arms its timerfd). Each slot is published ``LEAD`` before its instant and carries
the state *at* that instant, which is already determined then: every input acting before it
was commanded more than D_i earlier. So a daemon's tick samples the plant at the tick
instant, as the paper's zero-order hold assumes and the offline simulator computes. The
scenario clock starts on a slot that is a whole number of every frame's cycle, once every
daemon reports STANDBY; until then the vehicles stand still in their initial state. Stdout
carries one ``event=...`` line per phase for the orchestrator.
"""

from __future__ import annotations

import asyncio
import gc
import json
import logging
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import can
import numpy as np

from cacc.contract import Codec, DriverHmi, ImuAccel, RadarTarget, V2vState, WheelSpeed
from cacc.errors import FrameError
from cacc.modes import Code, Mode
from cacc.plant import ExactPlatoon
from cacc.scenario import DRIVER_BRAKE, ENGAGE_PRESS, Scenario
from cacc.sim import initial_positions
from caccd import logs
from caccd.loop import LoopShell, drain
from caccd.rt import leave_realtime, lock_touched
from caccd.stats import TickStats

from .dbw import DriveByWire
from .injector import Injector
from .radio import V2vRadio

LEAD = 0.002  # s (scenario time) a slot's frames go out before the tick they are for
LATE = 0.001  # s: a slot published later than this counts as late
LATE_KEPT = 1000  # late slots whose times the summary keeps
FIRST_SLOTS = 10  # slots between the HIL's start and its first publication
STALL_REPORT = 0.015  # s a wake-up may be late before it is worth a line on stdout
WALL_READINGS = 3  # wall readings, each between two monotonic ones, for the start's stamp
SENSOR_FRAMES = ("RADAR_TARGET", "WHEEL_SPEED", "IMU_ACCEL", "DRIVER_HMI")


def say(event: str, **fields: Any) -> None:
    print(logs.line(event=event, **fields), flush=True)


def wall_at(t: float, clock: Callable[[], float], time_scale: float,
            readings: int = WALL_READINGS) -> float:
    """The wall-clock time at ``clock`` time ``t``: of ``readings`` wall readings each taken
    between two of ``clock``, the one in the tightest pair (a preemption between two
    readings widens their pair, which is then passed over)."""
    best = (math.inf, 0.0)
    for _ in range(readings):
        before = clock()
        wall = time.time()
        after = clock()
        if after - before < best[0]:
            best = (after - before, wall + (t - (before + after) / 2) * time_scale)
    return best[1]


def _ms(seconds: float) -> int:
    return round(seconds * 1000)


@dataclass(eq=False)
class Follower:
    """One follower's channel and the ECUs the HIL emulates on it."""

    bus: can.BusABC
    dbw: DriveByWire
    radio: V2vRadio  # carries the predecessor's V2V to this follower
    radius: float  # m, wheel radius
    command: float = 0.0  # the drive-by-wire's output as last given to the plant
    acted: float = -math.inf  # clock time up to which the drive-by-wire has run
    mode: int | None = None  # as the daemon's CACC_STATUS says
    v2v_ok: bool = False
    counters: dict[str, int] = field(default_factory=dict)
    sent: int = 0
    received: int = 0
    bad: int = 0
    send_errors: int = 0


@dataclass(frozen=True)
class Grid:
    """Publication slots: every ``slot`` seconds of the (scaled) monotonic clock."""

    slot: float  # s, the largest period that divides Ts and every published frame's cycle
    every: dict[str, int]  # frame -> slots between two of its frames
    tick: int  # slots per tick Ts
    sync: int  # slots in which every frame's phase repeats: the scenario starts on one

    @classmethod
    def of(cls, codec: Codec, ts: float) -> Grid:
        cycles = {n: _ms(codec.cycle_time(n)) for n in SENSOR_FRAMES}
        slot = math.gcd(_ms(ts), *cycles.values())
        every = {n: c // slot for n, c in cycles.items()}
        tick = _ms(ts) // slot
        return cls(slot / 1000, every, tick, math.lcm(tick, *every.values()))


@dataclass
class SlotTiming:
    """How the HIL kept its slots: lateness and compute per published slot, the late ones,
    wake-ups, the armed wake-up, the CPU it spent on the scenario, collector pauses."""

    stats: TickStats = field(default_factory=lambda: TickStats(window=100_000))
    late_slots: int = 0  # published more than LATE after their time
    # the late ones' (wall time of the wake-up, lateness in ms), the first LATE_KEPT: the
    # report lines them up with the freeze probe's stops, which are in wall time
    late: list[tuple[float, float]] = field(default_factory=list)
    wakes: int = 0
    armed: float = math.inf  # clock time the timer is set for
    timer_start: float = 0.0  # clock time the timer started
    cpu_at_start: float = 0.0  # process CPU s when the scenario started
    cpu_scenario: float = 0.0  # process CPU s the scenario took
    gc_ms: float = 0.0  # collector pauses since the last slot
    gc_t0: float = 0.0


class Hil:
    def __init__(self, sc: Scenario, buses: list[can.BusABC], out: Path | None = None,
                 clock: Callable[[], float] | None = None, time_scale: float = 1.0) -> None:
        if len(buses) != len(sc.followers):
            raise ValueError(f"{len(sc.followers)} followers need as many buses, "
                             f"got {len(buses)}")
        self.sc, self.out = sc, out
        self.time_scale = time_scale  # wall seconds per scenario second (see caccd --time-scale)
        self.shell = LoopShell(time_scale, clock)
        self.clock = self.shell.clock
        self.codec = Codec()
        self.grid = Grid.of(self.codec, sc.ts)
        self.n = len(sc.followers) + 1
        self.rng = np.random.default_rng(sc.hil.seed)
        self.followers = self._make_followers(buses)
        # its own generator: faults never shift the noise and loss draws of a run
        self.injector = Injector(sc.faults, self.codec, np.random.default_rng(sc.hil.seed + 1))
        self.plant = self._make_plant()
        self.lengths = np.array([sc.leader.length] + [f.config.length for f in sc.followers])
        self.rec = {k: np.full((sc.ticks, self.n), np.nan) for k in ("x", "v", "a", "u")}
        self._init_run_state()

    def _make_followers(self, buses: list[can.BusABC]) -> list[Follower]:
        h = self.sc.hil
        return [Follower(bus, DriveByWire(self.codec, h.setpoint_timeout, h.coast_time,
                                          h.fallback_decel),
                         V2vRadio(f.config.comm_delay_ticks * f.config.ts, h.v2v_loss,
                                  h.v2v_jitter, self.rng), f.config.wheel_radius)
                for f, bus in zip(self.sc.followers, buses, strict=True)]

    def _make_plant(self) -> ExactPlatoon:
        sc = self.sc
        # the vehicles as they are (a scenario's plant:), which their controllers may not know
        acts = [f.plant for f in sc.followers]
        self.gains = [1.0] + [p.gain for p in acts]
        delays = [sc.leader.delay_ticks * sc.ts] + [p.delay_ticks * sc.ts for p in acts]
        self.lead = min(LEAD, 0.5 * min(delays)) if min(delays) > 0 else 0.0
        plant = ExactPlatoon([sc.leader.tau] + [p.tau for p in acts], delays, sc.plant_step)
        v0 = np.array([sc.leader.speed] + [f.speed for f in sc.followers])
        plant.set_state(initial_positions(sc), v0, np.zeros(self.n))
        return plant

    def _init_run_state(self) -> None:
        self.t_start: float | None = None  # clock time of scenario t = 0, once chosen
        self.n0 = 0  # slot index of scenario t = 0
        self.next_slot: int | None = None  # the next slot to publish
        self.complete = False
        self.failed = False
        self.mode_changes: list[tuple[float, int, str]] = []
        self.leader_seq = 0
        self.timing = SlotTiming()
        self._last_progress = -1
        self._driver_seen = -math.inf  # clock time up to which driver events were applied

    # -- time ----------------------------------------------------------------------------------

    @property
    def running(self) -> bool:
        return self.t_start is not None

    def scenario_time(self, now: float | None = None) -> float:
        if self.t_start is None:
            return 0.0
        return (self.clock() if now is None else now) - self.t_start

    def slot_time(self, n: int) -> float:
        return n * self.grid.slot

    # -- bus -----------------------------------------------------------------------------------

    def _send(self, i: int, name: str, value: object, t: float) -> None:
        f = self.followers[i]
        c = f.counters.get(name, 0)
        f.counters[name] = c + 1
        inj = self.injector
        if inj.faults:
            value = inj.value(i, name, value, t)
            c = inj.counter(i, name, c, t)
        data = self.codec.encode(name, value, c)
        if inj.faults:
            data = inj.payload(i, name, data, t)
        msg = can.Message(arbitration_id=self.codec.frame_id(name), is_extended_id=False,
                          data=data)
        for m in inj.route(i, name, msg, t) if inj.faults else (msg,):
            self._put(f, m)

    @staticmethod
    def _put(f: Follower, msg: can.Message) -> None:
        try:
            f.bus.send(msg, timeout=0)
            f.sent += 1
        except (can.CanError, OSError):
            f.send_errors += 1

    def on_message(self, i: int, msg: can.Message) -> None:
        now = self.clock()
        f = self.followers[i]
        f.received += 1
        name = self.codec.name_of(msg.arbitration_id)
        if name == "ACC_SETPOINT":
            self._on_setpoint(i, bytes(msg.data), max(self.arrival(msg, now), f.acted))
            return
        try:
            rec = self.codec.decode(msg.arbitration_id, msg.data)
        except FrameError:
            f.bad += 1
            return
        if name == "V2V_OUT" and i + 1 < len(self.followers):
            self._radio_submit(i + 1, rec.value, now)
        elif name == "CACC_STATUS":
            f.v2v_ok = not (rec.value.fault_v2v_stale or rec.value.fault_v2v_implausible)
            mode = rec.value.mode
            if mode != f.mode:
                self.mode_changes.append((self.scenario_time(now), i + 1, Mode(mode).name))
            f.mode = mode

    def arrival(self, msg: can.Message, now: float) -> float:
        """When ``msg`` reached this bus, in this clock. An ECU acts on a frame as it comes;
        this process may read it later, when the daemons held both CPUs or this process
        stalled. The interface's timestamp (the kernel's on SocketCAN, the relay's) says when:
        it is wall-clock, so it only moves ``now`` back by its age, and by the drive-by-wire's
        timeout at most (a clock step, a frame without a timestamp, an older frame: then the
        reading time). Judged by the reading time, a stall of this process longer than the
        timeout less a cycle made the emulated ECU fall back on setpoints that had come on
        time (the VM stage's paper-5, whose captures showed them every 10 ms)."""
        if msg.timestamp <= 0.0:
            return now
        age = (time.time() - msg.timestamp) / self.time_scale
        return now - age if 0.0 <= age <= self.sc.hil.setpoint_timeout else now

    def _on_setpoint(self, i: int, data: bytes, now: float) -> None:
        f = self.followers[i]
        self._dbw_due(i, now)  # a deadline that passed before this frame came comes first
        if self.injector.faults:
            got = self.injector.setpoint(i, data, self.scenario_time(now))
            if got is None:
                return
            data = got
        f.dbw.on_setpoint(self.codec.frame_id("ACC_SETPOINT"), data, now)
        self._actuate(i, now)
        self._rearm(f.dbw.next_deadline())

    def _radio_submit(self, i: int, value: V2vState, now: float) -> None:
        """Follower i's radio gets its predecessor's frame, sent at the predecessor's tick
        (the tick instant at or before ``now``: the leader's ticks are exactly on it)."""
        ts = self.sc.ts
        sent_at = math.floor(now / ts + 1e-6) * ts
        radio = self.followers[i].radio
        radio.submit(value, sent_at - self.lead,
                     *self.injector.radio(i, round(self.scenario_time(sent_at), 6)))
        self._rearm(radio.next_due())

    def _gc_watch(self, phase: str, _info: dict[str, int]) -> None:
        if phase == "start":
            self.timing.gc_t0 = time.perf_counter()
        else:
            self.timing.gc_ms += (time.perf_counter() - self.timing.gc_t0) * 1000

    def drain(self) -> None:
        """Read what is waiting on every bus before publishing (as the daemon's tick does)."""
        for i, f in enumerate(self.followers):
            drain(f.bus, self._listener(i), on_error=self.shell.receive_failed)

    def receive_failed(self, err: BaseException) -> None:
        """A channel failed on receive (its relay or interface is gone): the run cannot go
        on, and a reader left on a dead descriptor would spin."""
        say("error", code=Code.BUS_RECEIVE_FAILED.value, reason=f"receive failed: {err}")
        self.failed = True

    def _listener(self, i: int) -> Callable[[can.Message], None]:
        def listen(msg: can.Message) -> None:
            self.on_message(i, msg)

        return listen

    # -- the drive-by-wire and the plant's inputs ---------------------------------------------

    def _driver_brake(self, t: float) -> bool:
        b = self.sc.brake_tick
        return self.running and b is not None and t >= b * self.sc.ts - 1e-9

    def _actuate(self, i: int, now: float) -> None:
        """Give the plant follower i's drive-by-wire output at ``now`` if it changed."""
        f = self.followers[i]
        f.acted = max(f.acted, now)
        t = self.scenario_time(now)
        u = f.dbw.output(now, DRIVER_BRAKE if self._driver_brake(t) else 0.0,
                         float(self.plant.state[i + 1, 1]))
        if u != f.command:
            f.command = u
            if self.running:
                self.plant.command(i + 1, max(t, 0.0), self.gains[i + 1] * u)

    def _dbw_due(self, i: int, now: float) -> None:
        """Let follower i's drive-by-wire reach each deadline it passed, at its instant."""
        dbw = self.followers[i].dbw
        while (when := dbw.next_deadline()) <= now:
            self._actuate(i, when)

    def _driver_events(self) -> list[float]:
        """Clock times at which the scripted driver changes the drive-by-wire's input."""
        if self.t_start is None or self.sc.brake_tick is None:
            return []
        return [self.t_start + self.sc.brake_tick * self.sc.ts]

    # -- publication slots ---------------------------------------------------------------------

    def _sense(self, value: float, which: int) -> float:
        s = self.sc.hil.sensors
        if s.noise[which]:
            value += s.noise[which] * float(self.rng.standard_normal())
        value += s.bias[which]
        if s.quantum[which]:
            value = round(value / s.quantum[which]) * s.quantum[which]
        return value

    def driver(self, t: float | None = None) -> DriverHmi:
        """The driver's HMI at scenario time ``t`` (now, by default)."""
        if not self.running:
            return DriverHmi(False, False, False, 0.0)
        t = self.scenario_time() if t is None else t
        engage_t = self.sc.engage_tick * self.sc.ts
        return DriverHmi(engage_t - 1e-9 <= t < engage_t + ENGAGE_PRESS - 1e-9, False,
                         self._driver_brake(t), 0.0)

    def publish_sensors(self, n: int, t: float, now: float) -> None:
        """Slot n's frames: the V2V frames due, then the sensor and HMI frames with the state
        at scenario time ``t``, the slot's; channel by channel, so that each daemon gets its
        slot as one burst (one wake-up, not one per frame)."""
        st = self.plant.state
        every = self.grid.every
        for i in range(1, self.n):
            j = i - 1
            for v in self.followers[j].radio.due(now):
                self._send(j, "V2V_IN", v, t)
            if n % every["RADAR_TARGET"] == 0:
                spacing = st[i - 1, 0] - st[i, 0] - self.lengths[i - 1]
                self._send(j, "RADAR_TARGET", RadarTarget(
                    True, self._sense(spacing, 0), self._sense(st[i - 1, 1] - st[i, 1], 1)), t)
            if n % every["WHEEL_SPEED"] == 0:
                self._send(j, "WHEEL_SPEED",
                           WheelSpeed(self._sense(st[i, 1], 1) / self.followers[j].radius), t)
            if n % every["IMU_ACCEL"] == 0:
                self._send(j, "IMU_ACCEL", ImuAccel(self._sense(st[i, 2], 2)), t)
            if n % every["DRIVER_HMI"] == 0:
                self._send(j, "DRIVER_HMI", self.driver(t), t)

    def _leader_tick(self, k: int, at: float) -> None:
        """The leader's tick k at clock time ``at``: its command and its V2V frame."""
        sc = self.sc
        u0 = float(sc.leader.commands[min(k, sc.ticks - 1)]) if k >= 0 else 0.0
        if k >= 0:
            self.plant.command(0, k * sc.ts, u0)
        st = self.plant.state
        seq = self.leader_seq % self.codec.modulo("V2V_IN", "SeqNr")
        self._radio_submit(0, V2vState(seq, max(float(st[0, 1]), 0.0),
                                       float(st[0, 2]), u0), at)
        self.leader_seq += 1

    def _record(self, k: int) -> None:
        """Tick k's row of the trajectories (the state now is the state at t = k Ts)."""
        if 0 <= k < self.sc.ticks:
            st = self.plant.state
            self.rec["x"][k], self.rec["v"][k], self.rec["a"][k] = st[:, 0], st[:, 1], st[:, 2]
        if 1 <= k <= self.sc.ticks:  # the setpoints of tick k-1 have arrived by now
            self.rec["u"][k - 1, 1:] = [f.command for f in self.followers]
            self.rec["u"][k - 1, 0] = self.sc.leader.commands[k - 1]

    def publish_slot(self, n: int, now: float) -> None:
        """Slot n (and the ticks of any slots skipped before it): plant, records, frames."""
        g = self.grid
        first = n if self.next_slot is None else self.next_slot
        for m in range(first, n + 1):
            if m % g.tick:
                continue
            at = self.slot_time(m)
            k = (m - self.n0) // g.tick if self.running else -1
            if self.running and k >= 0:
                self.plant.advance_to(k * self.sc.ts)
                self._record(k)
                self._progress(k)
            self._leader_tick(k, at)
        # from the slot index, not the clock: a fault window's ends fall exactly on slots
        t = round((n - self.n0) * g.slot, 9) if self.running else 0.0
        if self.running and t >= 0:
            self.plant.advance_to(t)
        self.publish_sensors(n, t, now)
        self.next_slot = n + 1

    def _progress(self, k: int) -> None:
        sc = self.sc
        if k > sc.ticks and not self.complete:  # past the last tick's instant, not just before
            self.complete = True
            self.timing.cpu_scenario = time.process_time() - self.timing.cpu_at_start
            say("complete", t=f"{sc.duration:.2f}")
        second = int(k * sc.ts + 1e-9)
        if second != self._last_progress and k <= sc.ticks:
            self._last_progress = second
            # the wall clock at this scenario second: the report maps wall stamps through
            # these pairs (``cacc_hil.clockmap``), however the wall clock was slewed meanwhile
            assert self.t_start is not None
            wall = wall_at(self.t_start + second, self.clock, self.time_scale)
            say("progress", t=second, duration=f"{sc.duration:g}", wall=f"{wall:.6f}")

    # -- the event loop ------------------------------------------------------------------------

    def _deliver(self, now: float) -> None:
        """V2V frames, fault traffic and drive-by-wire deadlines that are due by now."""
        t = self.scenario_time(now)
        for i, f in enumerate(self.followers):
            for v in f.radio.due(now):
                self._send(i, "V2V_IN", v, t)
            if self.injector.faults:
                for m in self.injector.due(i, t):
                    self._put(f, m)
            self._dbw_due(i, now)
        for when in self._driver_events():
            if self._driver_seen < when <= now:
                for i in range(len(self.followers)):
                    self._actuate(i, when)
        self._driver_seen = now

    def next_wake(self) -> float:
        """The earliest clock time at which something falls due."""
        assert self.next_slot is not None
        when = self.slot_time(self.next_slot) - self.lead
        t_now = self.scenario_time()
        for i, f in enumerate(self.followers):
            when = min(when, f.radio.next_due(), f.dbw.next_deadline())
            if self.injector.faults and self.t_start is not None:
                when = min(when, self.t_start + self.injector.next_due(i, t_now))
        return min([when, *(w for w in self._driver_events() if w > self._driver_seen)])

    def first_wake(self, now: float) -> float:
        """The publication time of the first slot, FIRST_SLOTS slots or a little more after
        ``now``: on the grid like every later one (a slot's time less the lead), or that
        slot would go out as late as ``now`` is off the grid, up to a whole slot."""
        n = math.ceil((now + self.lead) / self.grid.slot - 1e-9) + FIRST_SLOTS
        return self.slot_time(n) - self.lead

    def _arm(self, when: float) -> None:
        self.timing.armed = when
        self.shell.arm(max(when, 1e-6))

    def _rearm(self, when: float) -> None:
        """Wake earlier than armed: a frame just made something due sooner."""
        if self.shell.timer is not None and when < self.timing.armed:
            self._arm(when)

    def on_timer(self) -> None:
        assert self.shell.timer is not None
        if not self.shell.timer.read():
            return
        woke = self.clock()
        self.timing.wakes += 1
        self.drain()
        slot = math.floor((woke + self.lead) / self.grid.slot + 1e-9)
        if self.next_slot is None or slot >= self.next_slot:
            first = slot if self.next_slot is None else self.next_slot
            skipped = slot - first
            due = self.slot_time(first) - self.lead  # the oldest slot's publication time
            self.publish_slot(slot, woke)
            self._deliver(woke)  # the rest: faults' frames, deadlines, D_c = 0 frames
            if not self.running:
                self._check_start(slot, woke)
            lateness = self.shell.record(self.timing.stats, due, woke, skipped)
            if lateness > LATE:
                self.timing.late_slots += 1
                if len(self.timing.late) < LATE_KEPT:  # the wake-up's wall time
                    wall = wall_at(woke, self.clock, self.time_scale)
                    self.timing.late.append((round(wall, 4), round(lateness * 1000, 3)))
            if lateness > STALL_REPORT:
                say("stall", t=f"{self.scenario_time(woke):.3f}", ms=f"{lateness * 1000:.1f}",
                    slots=skipped, gc_ms=f"{self.timing.gc_ms:.1f}")
            self.timing.gc_ms = 0.0
        else:
            self._deliver(woke)
        self._arm(self.next_wake())

    def _check_start(self, slot: int, now: float) -> None:
        """Start once every daemon waits in STANDBY with V2V flowing, so all engage alike,
        on a slot where every frame's cycle begins: the HMI's engage frame then reaches
        every daemon in the tick at which the offline simulator engages it."""
        fs = self.followers
        if all(f.mode == Mode.STANDBY and f.v2v_ok for f in fs):
            sync = self.grid.sync
            self.n0 = (slot // sync + 2) * sync
            self.t_start = self.slot_time(self.n0)
            self.plant.t = 0.0
            # as the drive-by-wires hold now, through each powertrain's gain
            self.plant.u[1:] = [g * f.command for g, f in zip(self.gains[1:], fs, strict=True)]
            self.timing.cpu_at_start = time.process_time()
            # the report lines the recordings' wall stamps up with the tick grid through this
            wall = wall_at(self.t_start, self.clock, self.time_scale)
            # t = 0 on CLOCK_MONOTONIC itself, read off no other clock: the bench times its
            # process faults on it, as this process times the reactions
            mono = self.t_start * self.time_scale
            say("started", wall=f"{wall:.6f}", mono=f"{mono:.6f}")
        elif now - self.timing.timer_start > self.sc.hil.start_timeout:
            waiting = [i + 1 for i, f in enumerate(fs)
                       if f.mode != Mode.STANDBY or not f.v2v_ok]
            say("error", reason=f"vehicles {waiting} not in STANDBY with V2V after "
                f"{self.sc.hil.start_timeout:g} s")
            self.failed = True
            self.shell.stop()

    # -- lifecycle ---------------------------------------------------------------------------

    async def run(self) -> int:
        def start() -> None:
            # a full collection over everything loaded at start-up stalls a loop for ~0.2 s:
            # do it once now and keep those objects out of every later collection
            gc.collect()
            gc.freeze()
            gc.callbacks.append(self._gc_watch)
            # the plant is real-time as the daemons are: none of its pages read back from
            # disk mid-run (a refusal is logged and the run goes on)
            say("realtime", setting="lock_memory", **lock_touched())
            self.timing.timer_start = self.clock()
            self._arm(self.first_wake(self.timing.timer_start))
            say("waiting", vehicles=self.n - 1, slot=self.grid.slot)

        def last_word() -> None:
            leave_realtime()  # writing the results must not hold up the bench's others
            gc.callbacks.remove(self._gc_watch)

        try:
            await self.shell.serve(self.on_timer,
                                   [(f.bus, [self._listener(i)])
                                    for i, f in enumerate(self.followers)], start,
                                   last_word=last_word, on_receive_error=self.receive_failed)
        finally:
            if self.out is not None:
                self.write(self.out)
        return 1 if self.failed else 0

    def summary(self) -> dict[str, Any]:
        s = self.timing.stats.summary()
        fs = self.followers
        return {
            "scenario": self.sc.name, "complete": self.complete,
            "duration": self.sc.duration, "slot": self.grid.slot, "lead": self.lead,
            "deadline": {"slots": s.ticks, "late_slots": self.timing.late_slots,
                         "late_fraction": self.timing.late_slots / s.ticks if s.ticks else 0.0,
                         "skipped_slots": s.overruns, "longest_skip": s.longest_stall,
                         "wakes": self.timing.wakes, "late": self.timing.late,
                         **s.as_ms()},
            "cpu_seconds_scenario": round(self.timing.cpu_scenario, 3),
            "plant": {"late_commands": self.plant.late_commands},
            "frames": [{"vehicle": i + 1, "sent": f.sent, "received": f.received,
                        "undecodable": f.bad, "send_errors": f.send_errors,
                        "v2v_in_submitted": f.radio.submitted,
                        "v2v_in_lost": f.radio.lost,
                        "setpoints": f.dbw.counts} for i, f in enumerate(fs)],
            "dbw_events": [{"vehicle": i + 1, "t": round(t - (self.t_start or 0.0), 3),
                            "code": c.value, "event": e}
                           for i, f in enumerate(fs) for t, c, e in f.dbw.events],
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
