"""The asyncio shell that the daemon and the HIL both run in.

A clock (``time.monotonic``, or K times slower for an emulated machine too slow for real
time), a timerfd on the running loop armed in that clock's seconds, SIGTERM/SIGINT, one
``can.Notifier`` per bus on the same loop, and a teardown in a fixed order: stop the timer,
let the owner say its last word, stop the Notifiers. The owner decides what a wake-up does
(the daemon ticks, the HIL publishes and delivers) and reads its timing through ``record``.

A bus that fails on receive (its interface went down, its relay closed the connection) makes
the Notifier's read raise inside the loop, where the exception would only be logged, with a
traceback, and the reader, still registered on a descriptor that stays readable, would raise
again at every iteration: a loop spinning on one core. The shell stops reading at the first
such error, hands it to the owner once, and stops.
"""

from __future__ import annotations

import asyncio
import contextlib
import signal
import time
from collections.abc import Callable, Sequence
from typing import Any

import can

from .stats import DeadlineStats
from .ticker import TimerFd

DRAIN_LIMIT = 256  # frames read at one wake-up at most

Listener = Callable[[can.Message], None]
ErrorHandler = Callable[[BaseException], None]
BusLost = Callable[[can.BusABC, BaseException], None]
RECEIVE_ERRORS = (can.CanError, OSError)  # what a bus's recv raises when the bus fails


def scaled_clock(time_scale: float) -> Callable[[], float]:
    """Seconds of a clock that runs ``time_scale`` times slower than CLOCK_MONOTONIC."""
    if time_scale == 1.0:
        return time.monotonic
    return lambda: time.monotonic() / time_scale


def drain(bus: can.BusABC, handle: Listener, limit: int = DRAIN_LIMIT,
          on_error: ErrorHandler | None = None) -> None:
    """Read every frame already waiting on ``bus`` before a wake-up acts on its inputs.

    The Notifier takes one frame per loop iteration, so after any delay the timer and a
    backlog of frames are ready together; without this a tick would sample stale inputs
    while fresh ones sit in the socket. ``limit`` keeps a babbling bus from starving it.
    A receive error ends the drain and goes to ``on_error``: the wake-up goes on with what
    it has.
    """
    for _ in range(limit):
        try:
            msg = bus.recv(0)
        except RECEIVE_ERRORS as err:
            if on_error is not None:
                on_error(err)
            return
        if msg is None:
            return
        handle(msg)


class LoopShell:
    def __init__(self, time_scale: float = 1.0,
                 clock: Callable[[], float] | None = None) -> None:
        self.time_scale = time_scale  # wall seconds per clock second
        self.clock = clock or scaled_clock(time_scale)
        self.timer: TimerFd | None = None
        self._stop = asyncio.Event()
        self._notifiers: list[can.Notifier] = []
        self._by_bus: dict[int, can.Notifier] = {}  # id(bus) -> its Notifier, while it reads
        self._on_receive_error: ErrorHandler | None = None  # the owner's, from serve()
        self._on_bus_lost: BusLost | None = None
        self.receive_error: BaseException | None = None  # the first, once a bus failed

    def arm(self, at: float, period: float = 0.0) -> None:
        """Wake at clock time ``at``, then every ``period`` clock seconds (0: once)."""
        assert self.timer is not None
        self.timer.arm(at * self.time_scale, period * self.time_scale)

    def record(self, stats: DeadlineStats, due: float, woke: float, missed: int) -> float:
        """One wake-up's timing: lateness against its deadline ``due``, compute until now."""
        lateness = woke - due
        stats.record(lateness, self.clock() - woke, missed)
        return lateness

    def stop(self) -> None:
        self._stop.set()

    @property
    def stopping(self) -> bool:
        return self._stop.is_set()

    async def serve(self, on_timer: Callable[[], None],
                    buses: Sequence[tuple[can.BusABC, list[Listener]]],
                    start: Callable[[], None],
                    on_signal: Callable[[str], None] | None = None,
                    last_word: Callable[[], None] | None = None,
                    on_receive_error: ErrorHandler | None = None,
                    on_bus_lost: BusLost | None = None) -> None:
        """Run until ``stop()``, a signal or a bus's receive error: ``start`` arms the
        timer, ``on_timer`` runs at each expiry, ``last_word`` after the timer stopped and
        before the buses' readers do (the daemon's shutdown frames), ``on_receive_error``
        once, at the first receive error of any bus. With ``on_bus_lost``, a bus that fails
        while others still read stops alone and is handed to it; the last one's failure
        is the receive error."""
        loop = asyncio.get_running_loop()
        self._on_receive_error = on_receive_error
        self._on_bus_lost = on_bus_lost
        loop.set_exception_handler(self._exception_handler)
        for sig in (signal.SIGTERM, signal.SIGINT):
            # outside the main thread (in-process tests) the caller drives stop()
            with contextlib.suppress(ValueError, RuntimeError):
                loop.add_signal_handler(sig, on_signal or (lambda _name: self.stop()),
                                        signal.Signals(sig).name)
        notifiers = [can.Notifier(bus, listeners, loop=loop) for bus, listeners in buses]
        self._notifiers = notifiers
        self._by_bus = {id(bus): n for (bus, _l), n in zip(buses, notifiers, strict=True)}
        self.timer = TimerFd()
        start()
        loop.add_reader(self.timer.fileno(), on_timer)
        try:
            await self._stop.wait()
        finally:
            loop.remove_reader(self.timer.fileno())
            self.timer.close()
            if last_word is not None:
                last_word()
            for n in notifiers:
                n.stop(timeout=0.2)

    def reading(self, bus: can.BusABC) -> bool:
        """Whether ``bus`` is still read (False once it failed and stopped alone)."""
        return id(bus) in self._by_bus or not self._by_bus

    def receive_failed(self, err: BaseException, bus: can.BusABC | None = None) -> None:
        """A bus failed on receive (a Notifier's read, or a ``drain`` given this as its
        ``on_error``): stop reading every bus now, tell the owner (the first time only),
        and stop the loop; or, with an ``on_bus_lost`` owner and other buses still read,
        stop reading ``bus`` alone."""
        if bus is not None and self._on_bus_lost is not None:
            notifier = self._by_bus.get(id(bus))
            if notifier is None and self._by_bus:
                return  # already stopped alone: a late echo of its failure
            if notifier is not None and len(self._by_bus) > 1:
                del self._by_bus[id(bus)]
                notifier.stop(timeout=0.0)
                self._on_bus_lost(bus, err)
                return
        self._by_bus.clear()
        for n in self._notifiers:
            n.stop(timeout=0.0)
        if self.receive_error is None:
            self.receive_error = err
            if self._on_receive_error is not None:
                self._on_receive_error(err)
        self.stop()

    def _exception_handler(self, loop: asyncio.AbstractEventLoop,
                           context: dict[str, Any]) -> None:
        err = context.get("exception")
        if isinstance(err, RECEIVE_ERRORS):  # raised by a Notifier's read of its bus
            # the reader's handle carries the bus it was reading (Notifier's add_reader)
            args = getattr(context.get("handle"), "_args", ()) or ()
            bus = next((a for a in args if isinstance(a, can.BusABC)), None)
            self.receive_failed(err, bus)
        else:
            loop.default_exception_handler(context)
