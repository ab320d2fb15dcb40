"""The emulated world as a pure step: the platoon's plant, the leader, the scripted driver,
the sensors, each follower's drive-by-wire and V2V radio, and the fault injector.

No I/O, no clock, no logging. The shell (``cacc_hil.hil``) reads the clock and the buses and
calls two inputs: ``on_frame`` (a frame a daemon sent, with the instant it reached the bus)
and ``wake`` (the clock time the timer fired). The world answers through two outboxes that
the shell empties after each call: ``outbox``, the frames to put on each follower's channel
in order, and ``happened``, what the shell reports (the scenario started or completed, a
scenario second passed, the daemons never got ready). ``next_wake`` says when it next has
something to do. Given the same inputs it gives the same trajectories, bit for bit: that is
how ``cacc_hil.world.journal`` replays a bench run's HIL without a bus.

Event-driven and exact: the plant (``cacc.plant.ExactPlatoon``) is integrated in closed form
from one input change to the next, and the world only acts when something falls due: a
publication slot, a V2V delivery, a drive-by-wire deadline (stale setpoint, end of the
coast), a driver action or a fault's frame.

Publication slots lie on the daemons' tick grid (multiples of Ts, as ``caccd`` arms its
timerfd). Each slot is published ``LEAD`` before its instant and carries the state *at* that
instant, which is already determined then: every input acting before it was commanded more
than D_i earlier. So a daemon's tick samples the plant at the tick instant, as the paper's
zero-order hold assumes and the offline simulator computes. The scenario clock starts on a
slot that is a whole number of every frame's cycle, once every daemon reports STANDBY; until
then the vehicles stand still in their initial state.
"""

from __future__ import annotations

import math

import can
import numpy as np

from cacc.contract import Codec, DriverHmi, ImuAccel, RadarTarget, V2vState, WheelSpeed
from cacc.errors import FrameError
from cacc.modes import Mode
from cacc.plant import Array, ExactPlatoon
from cacc.scenario import DRIVER_BRAKE, ENGAGE_PRESS, Scenario
from cacc.sim import initial_positions
from cacc_hil.world.dbw import DriveByWire
from cacc_hil.world.injector import Injector
from cacc_hil.world.parts import (
    FIRST_SLOTS,
    LEAD,
    TRAJECTORIES,
    FollowerEcus,
    Grid,
    Happened,
    Happening,
    Published,
    Sensors,
)
from cacc_hil.world.radio import V2vRadio


class World:
    def __init__(self, sc: Scenario, codec: Codec | None = None) -> None:
        self.sc = sc
        self.codec = codec or Codec()
        self.grid = Grid.of(self.codec, sc.ts)
        self.n = len(sc.followers) + 1
        self.rng = np.random.default_rng(sc.hil.seed)
        self.sense = Sensors(sc.hil.sensors, self.rng)
        self.followers = self._make_followers()
        # its own generator: faults never shift the noise and loss draws of a run
        self.injector = Injector(sc.faults, self.codec, np.random.default_rng(sc.hil.seed + 1))
        self.plant = self._make_plant()
        self.lengths = np.array([sc.leader.length] + [f.config.length for f in sc.followers])
        self.rec = {k: np.full((sc.ticks, self.n), np.nan) for k in TRAJECTORIES}
        self.outbox: list[tuple[int, can.Message]] = []  # (follower index, frame), in order
        self.happened: list[Happening] = []
        self.t_start: float | None = None  # clock time of scenario t = 0, once chosen
        self.n0 = 0  # slot index of scenario t = 0
        self.next_slot: int | None = None  # the next slot to publish
        self.complete = False
        self.mode_changes: list[tuple[float, int, str]] = []
        self.leader_seq = 0
        self._last_second = -1
        self._driver_seen = -math.inf  # clock time up to which driver events were applied
        self._sooner = math.inf  # the earliest deadline the current input made

    def _make_followers(self) -> list[FollowerEcus]:
        h = self.sc.hil
        return [FollowerEcus(DriveByWire(self.codec, h.setpoint_timeout, h.coast_time,
                                         h.fallback_decel),
                             V2vRadio(f.config.comm_delay_ticks * f.config.ts, h.v2v_loss,
                                      h.v2v_jitter, self.rng), f.config.wheel_radius)
                for f in self.sc.followers]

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

    # -- time ----------------------------------------------------------------------------------

    @property
    def running(self) -> bool:
        return self.t_start is not None

    def scenario_time(self, now: float) -> float:
        return 0.0 if self.t_start is None else now - self.t_start

    def slot_time(self, n: int) -> float:
        return n * self.grid.slot

    def first_wake(self, now: float) -> float:
        """The publication time of the first slot, FIRST_SLOTS slots or a little more after
        ``now``: on the grid like every later one (a slot's time less the lead), or that
        slot would go out as late as ``now`` is off the grid, up to a whole slot."""
        n = math.ceil((now + self.lead) / self.grid.slot - 1e-9) + FIRST_SLOTS
        return self.slot_time(n) - self.lead

    def next_wake(self, now: float) -> float:
        """The earliest clock time at which something falls due."""
        assert self.next_slot is not None
        when = self.slot_time(self.next_slot) - self.lead
        t_now = self.scenario_time(now)
        for i, f in enumerate(self.followers):
            when = min(when, f.radio.next_due(), f.dbw.next_deadline())
            if self.injector.faults and self.t_start is not None:
                when = min(when, self.t_start + self.injector.next_due(i, t_now))
        return min([when, *(w for w in self._driver_events() if w > self._driver_seen)])

    # -- the two inputs ------------------------------------------------------------------------

    def on_frame(self, i: int, frame_id: int, data: bytes, now: float,
                 age: float | None = None) -> float:
        """A frame follower i's daemon sent, read at clock time ``now``; ``age`` (clock s)
        is how long before ``now`` it reached the bus, by the interface's stamp (None: no
        stamp). Returns the earliest deadline it made (inf: none), for the shell's timer."""
        self._sooner = math.inf
        f = self.followers[i]
        f.received += 1
        name = self.codec.name_of(frame_id)
        if name == "ACC_SETPOINT":
            self._on_setpoint(i, data, max(self._arrival(now, age), f.acted))
            return self._sooner
        try:
            rec = self.codec.decode(frame_id, data)
        except FrameError:
            f.bad += 1
            return self._sooner
        if name == "V2V_OUT" and i + 1 < len(self.followers):
            self._radio_submit(i + 1, rec.value, now)
        elif name == "CACC_STATUS":
            f.v2v_ok = not (rec.value.fault_v2v_stale or rec.value.fault_v2v_implausible)
            mode = rec.value.mode
            if mode != f.mode:
                self.mode_changes.append((self.scenario_time(now), i + 1, Mode(mode).name))
            f.mode = mode
        return self._sooner

    def wake(self, now: float, waited: float) -> Published | None:
        """The timer fired at clock time ``now``, ``waited`` s after the world's first
        wake-up was armed: publish the slot due (and the ticks of any it skipped), then
        deliver what else is due. None: no slot was due, only deliveries."""
        slot = math.floor((now + self.lead) / self.grid.slot + 1e-9)
        if self.next_slot is not None and slot < self.next_slot:
            self._deliver(now)
            return None
        first = slot if self.next_slot is None else self.next_slot
        self._publish_slot(slot, now)
        self._deliver(now)  # the rest: faults' frames, deadlines, D_c = 0 frames
        if not self.running:
            self._check_start(slot, waited)
        return Published(self.slot_time(first) - self.lead, slot - first)

    # -- frames out ----------------------------------------------------------------------------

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
        msg = self.codec.message(name, data)
        for m in inj.route(i, name, msg, t) if inj.faults else (msg,):
            self.outbox.append((i, m))

    def _arrival(self, now: float, age: float | None) -> float:
        """When a frame reached the bus: an ECU acts on a frame as it comes, this world's
        shell may read it later (the daemons held both CPUs, or the shell stalled). The
        stamp moves ``now`` back by its age, and by the drive-by-wire's timeout at most (a
        clock step, a frame without a stamp, an older frame: then the reading time). Judged
        by the reading time, a stall of the shell longer than the timeout less a cycle made
        the emulated ECU fall back on setpoints that had come on time."""
        if age is None:
            return now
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
        self._sooner = min(self._sooner, f.dbw.next_deadline())

    def _radio_submit(self, i: int, value: V2vState, now: float) -> None:
        """Follower i's radio gets its predecessor's frame, sent at the predecessor's tick
        (the tick instant at or before ``now``: the leader's ticks are exactly on it)."""
        ts = self.sc.ts
        sent_at = math.floor(now / ts + 1e-6) * ts
        radio = self.followers[i].radio
        radio.submit(value, sent_at - self.lead,
                     *self.injector.radio(i, round(self.scenario_time(sent_at), 6)))
        self._sooner = min(self._sooner, radio.next_due())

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

    def driver(self, t: float) -> DriverHmi:
        """The driver's HMI at scenario time ``t``."""
        if not self.running:
            return DriverHmi(False, False, False, 0.0)
        engage_t = self.sc.engage_tick * self.sc.ts
        return DriverHmi(engage_t - 1e-9 <= t < engage_t + ENGAGE_PRESS - 1e-9, False,
                         self._driver_brake(t), 0.0)

    def _publish_sensors(self, n: int, t: float, now: float) -> None:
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
                    True, self.sense(spacing, 0), self.sense(st[i - 1, 1] - st[i, 1], 1)), t)
            if n % every["WHEEL_SPEED"] == 0:
                self._send(j, "WHEEL_SPEED",
                           WheelSpeed(self.sense(st[i, 1], 1) / self.followers[j].radius), t)
            if n % every["IMU_ACCEL"] == 0:
                self._send(j, "IMU_ACCEL", ImuAccel(self.sense(st[i, 2], 2)), t)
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

    def _publish_slot(self, n: int, now: float) -> None:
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
        self._publish_sensors(n, t, now)
        self.next_slot = n + 1

    def _progress(self, k: int) -> None:
        sc = self.sc
        if k > sc.ticks and not self.complete:  # past the last tick's instant, not just before
            self.complete = True
            self.happened.append(Happening(Happened.COMPLETE))
        second = int(k * sc.ts + 1e-9)
        if second != self._last_second and k <= sc.ticks:
            self._last_second = second
            self.happened.append(Happening(Happened.SECOND, second=second))

    def _deliver(self, now: float) -> None:
        """V2V frames, fault traffic and drive-by-wire deadlines that are due by now."""
        t = self.scenario_time(now)
        for i, f in enumerate(self.followers):
            for v in f.radio.due(now):
                self._send(i, "V2V_IN", v, t)
            if self.injector.faults:
                for m in self.injector.due(i, t):
                    self.outbox.append((i, m))
            self._dbw_due(i, now)
        for when in self._driver_events():
            if self._driver_seen < when <= now:
                for i in range(len(self.followers)):
                    self._actuate(i, when)
        self._driver_seen = now

    def _check_start(self, slot: int, waited: float) -> None:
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
            self.happened.append(Happening(Happened.STARTED))
        elif waited > self.sc.hil.start_timeout:
            waiting = tuple(i + 1 for i, f in enumerate(fs)
                            if f.mode != Mode.STANDBY or not f.v2v_ok)
            self.happened.append(Happening(Happened.NOT_READY, waiting=waiting))

    # -- what it leaves ------------------------------------------------------------------------

    def trajectories(self) -> dict[str, Array]:
        """Per tick and vehicle: t, and x, v, a, u as recorded, and the spacing s."""
        x = self.rec["x"]
        s = np.full_like(x, np.nan)
        s[:, 1:] = x[:, :-1] - x[:, 1:] - self.lengths[:-1]
        return {"t": np.arange(self.sc.ticks) * self.sc.ts, **self.rec, "s": s}
