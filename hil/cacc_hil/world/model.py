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
The world's timing (event-driven, slots on the daemons' tick grid) is in the package's
docstring (``cacc_hil.world``).
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np

from cacc.contract import Codec, DriverHmi, V2vState
from cacc.errors import FrameError
from cacc.modes import Mode
from cacc.objects import RadarObject
from cacc.plant import Array
from cacc.scenario import DRIVER_BRAKE, Scenario
from cacc_hil.world.build import follower_ecus, platoon_plant
from cacc_hil.world.driver import ScriptedDriver
from cacc_hil.world.injector import Injector
from cacc_hil.world.outbound import Outbound
from cacc_hil.world.parts import (
    FIRST_SLOTS,
    Grid,
    Happened,
    Happening,
    Published,
)
from cacc_hil.world.road import Road
from cacc_hil.world.sensing import Sensors, Target, sensor_frames
from cacc_hil.world.trajectory import Trajectories
from cacc_hil.world.wiring import Wiring


class World:
    def __init__(self, sc: Scenario, codec: Codec | None = None) -> None:
        self.sc = sc
        self.codec = codec or Codec()
        self.grid = Grid.of(self.codec, sc.ts)
        self.n = len(sc.followers) + 1
        self.rng = np.random.default_rng(sc.hil.seed)
        self.sense = Sensors(sc.hil.sensors, self.rng)
        self.wires = [Wiring.of(f.config) for f in sc.followers]
        self.setpoint_at = [w.setpoint_frame(self.codec) for w in self.wires]
        self.followers = follower_ecus(sc, self.codec, self.rng, self.wires)
        self.drv = ScriptedDriver(sc)
        # its own generator: faults never shift the noise and loss draws of a run
        self.injector = Injector(sc.faults, self.codec, np.random.default_rng(sc.hil.seed + 1))
        self.plant, self.gains, self.lead = platoon_plant(sc)
        self.lengths = np.array([sc.leader.length] + [f.config.length for f in sc.followers])
        self.tracks = Trajectories(sc.ticks, sc.ts, self.lengths)
        self.road = Road(sc.road, self.lengths)
        self.out = Outbound(self.codec, self.injector, self.followers, self.wires)
        self.outbox = self.out.outbox  # the shell empties it after each input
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
        return min([when, *(w for w in self.drv.events(self.t_start) if w > self._driver_seen)])

    # -- the two inputs ------------------------------------------------------------------------

    def on_frame(self, i: int, frame_id: int, data: bytes, now: float,
                 age: float | None = None, k: int = 0) -> float:
        """A frame follower i's daemon sent on its channel ``k``, read at clock time
        ``now``; ``age`` (clock s) is how long before ``now`` it reached the bus, by the
        interface's stamp (None: no stamp). Returns the earliest deadline it made (inf:
        none), for the shell's timer."""
        self._sooner = math.inf
        f = self.followers[i]
        f.received += 1
        if (k, frame_id) == self.setpoint_at[i]:
            self._on_setpoint(i, frame_id, data, max(self._arrival(now, age), f.acted))
            return self._sooner
        name = self.codec.name_of(frame_id)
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

    # -- frames in ------------------------------------------------------------------------------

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

    def _on_setpoint(self, i: int, frame_id: int, data: bytes, now: float) -> None:
        f = self.followers[i]
        self._dbw_due(i, now)  # a deadline that passed before this frame came comes first
        if self.injector.faults:
            got = self.injector.setpoint(i, data, self.scenario_time(now))
            if got is None:
                return
            data = got
        f.dbw.on_setpoint(frame_id, data, now)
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

    def _actuate(self, i: int, now: float) -> None:
        """Give the plant follower i's drive-by-wire output at ``now`` if it changed."""
        f = self.followers[i]
        f.acted = max(f.acted, now)
        t = self.scenario_time(now)
        u = f.dbw.output(now, DRIVER_BRAKE if self.drv.brakes(t, self.running) else 0.0,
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

    # -- publication slots ---------------------------------------------------------------------

    def driver(self, t: float) -> DriverHmi:
        """The driver's HMI at scenario time ``t``."""
        return self.drv.hmi(t, self.running)

    def _publish_sensors(self, n: int, t: float, now: float) -> None:
        """Slot n's frames: the V2V frames due, then the sensor and HMI frames with the state
        at scenario time ``t``, the slot's; channel by channel, so that each daemon gets its
        slot as one burst (one wake-up, not one per frame)."""
        st = self.plant.state
        for i in range(1, self.n):
            j, f = i - 1, self.followers[i - 1]
            for v in f.radio.due(now):
                self.out.send(j, "V2V_IN", v, t)
            wire = self.out.wires[j]
            objects = partial(self._radar_objects, i, t) if wire.objects is not None else None
            for name, value in sensor_frames(n, self.grid.every, st, i,
                                             partial(self._radar_target, i, t), self.sense,
                                             f.radius, objects,
                                             wire.objects_every(self.grid.slot)):
                self.out.send(j, name, value, t)
            if n % self.grid.every["DRIVER_HMI"] == 0:
                self.out.send(j, "DRIVER_HMI", self.driver(t), t)
            self.out.flush(j, t)  # the car's own frames, where its profile maps the inputs

    def _radar_target(self, i: int, t: float) -> Target:
        """Follower i's radar's true target at scenario time ``t``: its predecessor, or,
        with traffic around it, what the radar's own selection picks."""
        st = self.plant.state
        if i not in self.road.sees:
            return True, float(st[i - 1, 0] - st[i, 0] - self.lengths[i - 1]), \
                float(st[i - 1, 1] - st[i, 1]), i
        self.road.place(st, t)
        c = self.road.target(i, st, t)
        return c.target is not None, c.spacing, c.rel_speed, c.target or 0

    def _radar_objects(self, i: int, t: float) -> list[RadarObject]:
        """Follower i's object radar's list at scenario time ``t``."""
        st = self.plant.state
        self.road.place(st, t)
        return self.road.seen(i, st, t)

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
                self.tracks.record(k, self.plant.state, [f.command for f in self.followers],
                                   self.sc.leader.commands)
                self._record_ahead(k)
                self._progress(k)
            self._leader_tick(k, at)
        # from the slot index, not the clock: a fault window's ends fall exactly on slots
        t = round((n - self.n0) * g.slot, 9) if self.running else 0.0
        if self.running and t >= 0:
            self.plant.advance_to(t)
        self._publish_sensors(n, t, now)
        self.next_slot = n + 1

    def _record_ahead(self, k: int) -> None:
        """With traffic, each follower's true gap to what is in its lane at tick k."""
        if not self.road.sees:
            return
        st, t = self.plant.state, k * self.sc.ts
        self.road.place(st, t)
        for i in self.road.sees:
            self.tracks.record_ahead(k, i, *self.road.ahead(i, st, t))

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
                self.out.send(i, "V2V_IN", v, t)
            self.out.fault_traffic(i, t)
            self._dbw_due(i, now)
        for when in self.drv.events(self.t_start):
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
        return self.tracks.arrays()
