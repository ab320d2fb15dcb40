"""The asyncio shell around ``tick_in_place``: sample, step, publish, keep the rate.

Frames arrive through ``can.Notifier`` on the running loop (``add_reader`` on the bus's file
descriptor). The tick is a timerfd on the same loop.
"""

from __future__ import annotations

import logging
import select
import time
from collections.abc import Callable

import can

from cacc.busfd import descriptor
from cacc.config import VehicleConfig
from cacc.contract import (
    AccelSetpoint,
    CaccStatus,
    Codec,
    ModeChangeFrame,
    TickStats,
    V2vState,
)
from cacc.control import Controller, initial_state
from cacc.modes import Code, Mode, Reason
from cacc.profile import DEFAULT_PROFILE, Contract, Profile
from cacc.profile_load import load_profile
from cacc.vehicle_codec import VehicleCodec

from . import rt, sdnotify
from .events import ModeChanged, Overrun, Running, TargetChanged, TickSummary, emit
from .inputs import Inputs, sample_inputs, stall_fault
from .logs import event
from .loop import LoopShell, drain
from .stats import DeadlineStats, Ring, Summary
from .step import Context, DaemonState, Sample, TickOutput, make_context, tick_in_place, unsend
from .ticker import next_boundary

STATS_REFRESH = 100  # ticks between percentile refreshes for the status frame


def _descriptors(buses: dict[str, can.BusABC]) -> dict[int, str] | None:
    """Each bus's file descriptor -> its channel, when every bus has one whose readiness
    says whether a frame waits (SocketCAN, the bench relay: no frames held in user space);
    else None."""
    out = {}
    for name, bus in buses.items():
        fd = descriptor(bus)
        if fd is None:
            return None
        out[fd] = name
    return out


class Service:
    def __init__(self, cfg: VehicleConfig, ctrl: Controller, bus: can.BusABC,
                 codec: Codec | None = None, notifier: sdnotify.Notifier | None = None,
                 clock: Callable[[], float] | None = None, time_scale: float = 1.0,
                 profile: Profile | None = None,
                 buses: dict[str, can.BusABC] | None = None) -> None:
        # time_scale K > 1 runs the tick K times slower than Ts, on a clock that runs K times
        # slower too, so the controller's discrete-time behaviour is unchanged: for emulated
        # machines too slow for real time (the VM test stage), never on a vehicle
        self.cfg = cfg
        self.time_scale = time_scale
        self.shell = LoopShell(time_scale, clock)
        self.clock = self.shell.clock
        self.bus = bus  # the setpoint's channel's bus
        self.codec = codec or Codec()
        self.profile = profile or load_profile(DEFAULT_PROFILE)
        # each logical channel's bus; the default profile's one channel is ``bus``
        self.buses = buses or {next(iter(self.profile.channels)): bus}
        self.vehicle = VehicleCodec(self.profile, cfg.wheel_radius) \
            if self.profile.used else None
        self.ctx: Context = make_context(cfg, ctrl)
        self.state = DaemonState(ctrl=initial_state(ctrl))
        self.inputs = Inputs(cfg, self.codec, self.state.ctrl.pred, self.profile, self.vehicle)
        p = self.profile
        self._bus_of = {"V2V_OUT": self.buses[p.v2v_out.channel],
                        "CACC_STATUS": self.buses[p.status_channel],
                        "CACC_TICK_STATS": self.buses[p.status_channel],
                        "CACC_MODE_CHANGE": self.buses[p.status_channel]}
        if isinstance(p.setpoint, Contract):
            self._bus_of["ACC_SETPOINT"] = self.buses[p.setpoint.channel]
        self.sd = notifier or sdnotify.Notifier()
        self.stats = DeadlineStats(window=cfg.summary_period_ticks)  # one summary line per window
        # radar frame arrival -> the tick that uses it; wake-up -> setpoint handed to the bus
        self.input_age = Ring(cfg.summary_period_ticks)
        self.setpoint_latency = Ring(cfg.summary_period_ticks)
        self._woke = 0.0
        self.summary: Summary = self.stats.summary()
        self.k = -1  # index of the newest deadline passed
        self.t0: float | None = None  # clock time of deadline 0
        self.ready = False
        self.sent = 0
        self.received = 0  # frames read from the bus, for CACC_STATUS.RxCount
        self.send_failures = 0
        self._failing = 0  # failures in the current burst
        self._counters = {name: 0 for name in
                          ("ACC_SETPOINT", "V2V_OUT", "CACC_STATUS", "CACC_TICK_STATS",
                           "CACC_MODE_CHANGE")}
        self.lost_channels: list[str] = []  # channels that failed on receive, in order
        self._readers = {n: self._reader(n, b) for n, b in self.buses.items()}
        self._fds = _descriptors(self.buses)
        # the widths of what the frames carry, from the DBC
        self.seq_modulo = self.codec.modulo("V2V_OUT", "SeqNr")
        self.rx_modulo = self.codec.modulo("CACC_STATUS", "RxCount")
        self.overrun_max = self.codec.modulo("CACC_STATUS", "OverrunCount") - 1  # saturates
        self._listener_errors = 0
        self.failure: Reason | None = None  # why the daemon stopped on its own, if it did
        self._stats_ticks = max(1, round(self.codec.cycle_time("CACC_TICK_STATS") / cfg.ts))
        self._change_ticks = max(1, round(self.codec.cycle_time("CACC_MODE_CHANGE") / cfg.ts))
        self._mode_sent = Mode.OFF  # the mode the last status frame carried
        self._change: ModeChangeFrame | None = None  # the last change, repeated until the next
        self._watchdog_ticks = (max(1, int(self.sd.watchdog_interval / 2 / cfg.ts / time_scale))
                                if self.sd.watchdog_interval else 0)

    # -- receive -----------------------------------------------------------------------------

    def on_message(self, msg: can.Message, channel: str | None = None) -> None:
        """Notifier listener. An exception here would vanish inside the loop: keep it."""
        self.received += 1
        try:
            self.inputs.on_message(msg, self.clock(), channel)
        except Exception as err:
            self._listener_errors += 1
            if self._listener_errors == 1:
                event(logging.ERROR, "listener_error", error=repr(err))

    def _listener(self, channel: str) -> Callable[[can.Message], None]:
        """Channel ``channel``'s Notifier listener: a frame, then the rest of its burst."""
        if len(self.buses) == 1:
            return self.on_burst
        bus = self.buses[channel]

        def on_burst(msg: can.Message) -> None:
            self.on_message(msg, channel)
            self._drain_one(channel, bus)

        return on_burst

    def _drain_one(self, channel: str, bus: can.BusABC) -> None:
        if self.shell.reading(bus):
            handle, failed = self._readers[channel]
            drain(bus, handle, on_error=failed)

    def _reader(self, channel: str, bus: can.BusABC
                ) -> tuple[Callable[[can.Message], None], Callable[[BaseException], None]]:
        """A channel's frame handler and receive-error handler for ``drain``, made once."""
        def handle(msg: can.Message) -> None:
            self.on_message(msg, channel)

        def failed(err: BaseException) -> None:
            self.shell.receive_failed(err, bus)

        return handle, failed

    def drain(self) -> None:
        if len(self.buses) == 1:
            drain(self.bus, self.on_message, on_error=self.shell.receive_failed)
            return
        fds = self._fds
        if fds is None:  # a bus without a descriptor (python-can's virtual): read each
            for channel, bus in self.buses.items():
                self._drain_one(channel, bus)
            return
        # one select over every channel, then read only those with frames waiting: an
        # empty read costs a system call and an exception per bus, three times a tick
        ready, _w, _x = select.select(fds, (), (), 0)
        for fd in ready:
            channel = fds[fd]
            self._drain_one(channel, self.buses[channel])

    def bus_lost(self, bus: can.BusABC, err: BaseException) -> None:
        """One of several channels failed on receive: its inputs age out into their own
        faults (their typed timeout codes), the other channels' inputs carry on."""
        channel = next(n for n, b in self.buses.items() if b is bus)
        self.lost_channels.append(channel)
        event(logging.ERROR, "channel_lost", code=Code.BUS_RECEIVE_FAILED.value,
              channel=channel, interface=str(getattr(bus, "channel_info", "?")),
              error=str(err), tick=self.k, mode=self.state.mode.name)

    def receive_failed(self, err: BaseException) -> None:
        """The bus failed on receive: no input can arrive any more, so the daemon says so
        once and stops (its last word still goes out if sending works); under systemd,
        Restart=on-failure starts it again, in OFF, waiting for its inputs and the driver."""
        channel = getattr(self.bus, "channel_info", "?")
        self.failure = Reason(Code.BUS_RECEIVE_FAILED, f"receive failed on {channel}: {err}")
        event(logging.ERROR, "receive_failed", code=Code.BUS_RECEIVE_FAILED.value,
              channel=channel, error=str(err), tick=self.k, mode=self.state.mode.name,
              wall=f"{time.time():.3f}")
        self.stop("receive failed")

    def on_burst(self, msg: can.Message) -> None:
        """Notifier listener: this frame, then the rest of its burst in the same loop
        iteration (the Notifier reads one frame per iteration; a sensor cycle is five)."""
        self.on_message(msg)
        self.drain()

    # -- the tick ----------------------------------------------------------------------------

    def sample(self, missed: int) -> Sample:
        internal = (Reason(Code.LISTENER_ERRORS, f"listener errors: {self._listener_errors}")
                    if self._listener_errors else None)
        internal = stall_fault(self.cfg, missed) or internal
        return sample_inputs(self.inputs, self.k, missed, self.clock(), internal)

    def on_timer(self) -> None:
        assert self.shell.timer is not None
        passed = self.shell.timer.read()
        if passed:
            self.advance(passed, self.clock())

    def advance(self, passed: int, woke: float) -> TickOutput:
        """One wake-up of the tick loop, the sequence that the timer, the tests, the
        benchmarks and the replay all run: ``passed`` deadlines went by since the last
        wake-up (more than one after a stall), at clock time ``woke``. Counts the missed
        slots, reads what waits on the bus, labels later frames with the next tick, ticks,
        and records the timing."""
        if self.t0 is None:  # driven without a timer: the first wake-up is on time
            self.t0 = woke - (self.k + passed) * self.cfg.ts
        self._woke = woke
        self.k += passed
        missed = passed - 1
        self.drain()
        self.inputs.tick = self.k + 1  # frames from now on are sampled at the next tick
        out = self.tick(missed)
        lateness = self.shell.record(self.stats, self.t0 + self.k * self.cfg.ts, woke, missed)
        if missed:
            emit(logging.WARNING, Overrun(self.k, missed, lateness * 1000, time.time()))
        return out

    def tick(self, missed: int) -> TickOutput:
        before = self.state.mode
        previous = self.state.ctrl.command
        sample = self.sample(missed)
        if sample.radar is not None:
            self.input_age.add(self.clock() - self.inputs.radar.rx_time)
        out = tick_in_place(self.ctx, self.state, sample)
        if out.reason:
            # the tick's deadline on CLOCK_MONOTONIC puts the change on the bench's tick grid
            # exactly however late this tick ran
            emit(logging.INFO if out.mode is not Mode.SAFE_STOP else logging.WARNING,
                 ModeChanged(self.k, before.name, out.mode.name, out.reason.text,
                             out.reason.code, time.time(), self._due_mono()))
            self.sd.notify(f"STATUS=mode={out.mode.name} ({out.reason})")
        if out.target_change is not None and sample.radar is not None:
            emit(logging.INFO, TargetChanged(self.k, out.previous_target or 0,
                                             sample.radar.target_id, sample.radar.spacing,
                                             out.target_change.code, time.time()))
        ok = self.publish(out)
        if not ok and out.engaged:
            unsend(self.state, previous)
        if ok and not self.ready:
            self.ready = True
            self.sd.notify("READY=1", f"STATUS=mode={out.mode.name}")
            event(logging.INFO, "ready", tick=self.k, mode=out.mode.name)
        # every _watchdog_ticks ticks, counting the missed ones: a wake-up that skipped the
        # multiple (an overrun) must not skip the ping, or a loop that only runs late is
        # killed by systemd as a hung one
        w = self._watchdog_ticks
        if w and self.k // w != (self.k - missed - 1) // w:
            self.sd.notify("WATCHDOG=1")
        if (self.k + 1) % STATS_REFRESH == 0:  # fresh for the next tick's frames, and
            self.summary = self.stats.summary()  # off this tick's path to the setpoint
        if self.k > 0 and self.k % self.cfg.summary_period_ticks == 0:
            self.log_summary()
        return out

    def _due_mono(self) -> float | None:
        """This tick's deadline in seconds of the unscaled clock (None: no timer yet)."""
        if self.t0 is None:
            return None
        return (self.t0 + self.k * self.cfg.ts) * self.time_scale

    # -- send --------------------------------------------------------------------------------

    def _send(self, name: str, value: object) -> bool:
        counter = self._counters[name]
        msg = self.codec.message(name, self.codec.encode(name, value, counter))
        return self._put(name, self._bus_of[name], msg, counter)

    def _send_setpoint(self, mode: Mode, engaged: bool, takeover: bool, command: float
                       ) -> bool:
        """The setpoint: our ACC_SETPOINT, or the vehicle's own request frame."""
        if self.vehicle is None or self.vehicle.setpoint is None:
            return self._send("ACC_SETPOINT", AccelSetpoint(int(mode), engaged, takeover,
                                                            command))
        counter = self._counters["ACC_SETPOINT"]
        channel, fid, data = self.vehicle.encode_setpoint(mode, engaged, takeover, command,
                                                          counter)
        msg = can.Message(arbitration_id=fid, is_extended_id=self.vehicle.setpoint_extended,
                          data=data)
        return self._put("ACC_SETPOINT", self.buses[channel], msg, counter)

    def _put(self, name: str, bus: can.BusABC, msg: can.Message, counter: int) -> bool:
        try:
            bus.send(msg, timeout=0)
        except (can.CanError, OSError) as err:
            self.send_failures += 1
            self._failing += 1
            if self._failing == 1:
                event(logging.ERROR, "send_failed", frame=name, error=str(err))
            return False
        self._counters[name] = counter + 1
        self.sent += 1
        if self._failing:
            event(logging.INFO, "send_recovered", failures=self._failing)
            self._failing = 0
        return True

    def publish(self, out: TickOutput) -> bool:
        ok = self._send_setpoint(out.mode, out.engaged, out.takeover, out.command)
        if ok and self._woke:
            self.setpoint_latency.add(self.clock() - self._woke)
        # a human-driven vehicle's best known "input" is its own acceleration
        u = out.command if out.engaged and ok else out.accel
        if out.own_state_valid:  # else the follower's V2V ages out instead of reading 0 m/s
            self._send("V2V_OUT", V2vState(self.k % self.seq_modulo, max(out.speed, 0.0),
                                                out.accel, u))
        self._send_mode_change(out)
        s, f = self.summary, out.faults
        self._send("CACC_STATUS", CaccStatus(
            mode=int(out.mode), takeover_request=out.takeover, fault_radar=f.radar,
            fault_wheel_speed=f.wheel_speed, fault_imu=f.imu, fault_v2v_stale=f.v2v_stale,
            fault_v2v_implausible=f.v2v_implausible, fault_hmi=f.hmi,
            fault_deadline=self.stats.overruns > 0, fault_send=self._failing > 0,
            fault_internal=f.internal, wake_lateness_p99=s.lateness_p99 * 1000,
            compute_p99=s.compute_p99 * 1000,
            overrun_count=min(self.stats.overruns, self.overrun_max),
            rx_count=self.received % self.rx_modulo))
        if self.k % self._stats_ticks == 0:
            self._send("CACC_TICK_STATS", TickStats(
                s.lateness_p50 * 1000, s.lateness_p99 * 1000, s.lateness_max * 1000,
                s.compute_max * 1000))
        return ok

    def _send_mode_change(self, out: TickOutput) -> None:
        """The mode change and its code, at once (before the status that shows the new mode,
        so a reader has the code when it sees the change), then every 100 ms until the next:
        a monitor that joins late, or lost one, still learns why."""
        if out.reason is not None and out.mode is not self._mode_sent:
            count = 0 if self._change is None else (self._change.change_count + 1) % 256
            self._change = ModeChangeFrame(int(out.mode), int(self._mode_sent),
                                           self.codec.code_number(out.reason.code), count)
            self._send("CACC_MODE_CHANGE", self._change)
        elif self._change is not None and self.k % self._change_ticks == 0:
            self._send("CACC_MODE_CHANGE", self._change)
        self._mode_sent = out.mode

    def log_summary(self) -> None:
        now = self.clock()
        s = self.stats.summary()
        inputs: dict[str, str] = {}
        for ch in self.inputs.channels:
            key = ch.name.replace(" ", "_").lower()
            inputs[f"{key}_age_ms"] = f"{ch.age(now) * 1000:.1f}" if ch.value else "never"
            bad = sum(v for k, v in ch.counts.items() if k not in ("frames",))
            if bad:
                inputs[f"{key}_bad"] = str(bad)
        a50, a99 = self.input_age.percentiles(50, 99)
        l50, l99 = self.setpoint_latency.percentiles(50, 99)
        emit(logging.INFO, TickSummary(
            tick=self.k, mode=self.state.mode.name, late_p50_ms=s.lateness_p50 * 1000,
            late_p99_ms=s.lateness_p99 * 1000, late_max_ms=s.lateness_max * 1000,
            compute_p99_ms=s.compute_p99 * 1000, overruns=s.overruns,
            longest_stall=s.longest_stall, sent=self.sent, send_failures=self.send_failures,
            v2v_filled=self.state.ctrl.pred.filled_count, major_faults=rt.major_faults(),
            input_age_p50_ms=a50 * 1000, input_age_p99_ms=a99 * 1000,
            setpoint_latency_p50_ms=l50 * 1000, setpoint_latency_p99_ms=l99 * 1000,
            inputs=inputs))

    # -- lifecycle ---------------------------------------------------------------------------

    def stop(self, why: str = "requested") -> None:
        if not self.shell.stopping:
            event(logging.INFO, "stopping", reason=why)
            self.shell.stop()

    def _start(self) -> None:
        ts = self.cfg.ts
        self.t0 = next_boundary(ts, self.clock()) + ts - (self.k + 1) * ts
        self.shell.arm(self.t0 + (self.k + 1) * ts, ts)
        emit(logging.INFO, Running(self.cfg.vehicle_id, ts,
                                   str(getattr(self.bus, "channel_info", "?"))))

    def _last_word(self) -> None:
        self.sd.notify("STOPPING=1")
        self.shutdown_frames()
        rt.leave_realtime()  # the last frame is out: the rest is not real-time

    async def run(self, max_ticks: int | None = None) -> None:
        def on_timer() -> None:
            self.on_timer()
            if max_ticks is not None and self.k + 1 >= max_ticks:
                self.stop("max ticks")

        try:
            await self.shell.serve(on_timer, [(bus, [self._listener(channel)])
                                              for channel, bus in self.buses.items()],
                                   self._start, on_signal=self.stop, last_word=self._last_word,
                                   on_receive_error=self.receive_failed,
                                   on_bus_lost=self.bus_lost if len(self.buses) > 1 else None)
        finally:
            self.log_summary()

    def shutdown_frames(self) -> None:
        """The last word on the bus: disengaged, zero command."""
        self.state.mode = Mode.OFF
        self._send_setpoint(Mode.OFF, False, False, 0.0)
        self._failing = 0
        faults = dict.fromkeys((f for f in CaccStatus.__dataclass_fields__
                                if f.startswith("fault_")), False)
        self._send("CACC_STATUS", CaccStatus(
            mode=int(Mode.OFF), takeover_request=False, **faults, wake_lateness_p99=0.0,
            compute_p99=0.0, overrun_count=min(self.stats.overruns, self.overrun_max),
            rx_count=self.received % self.rx_modulo))
