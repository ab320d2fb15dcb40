"""The asyncio shell that the daemon and the HIL both run in.

A clock (``time.monotonic``, or K times slower for an emulated machine too slow for real
time), a timerfd on the running loop armed in that clock's seconds, SIGTERM/SIGINT, one
``can.Notifier`` per bus on the same loop, and a teardown in a fixed order: stop the timer,
let the owner say its last word, stop the Notifiers. The owner decides what a wake-up does
(the daemon ticks, the HIL publishes and delivers) and reads its timing through ``record``.
"""

from __future__ import annotations

import asyncio
import contextlib
import signal
import time
from collections.abc import Callable, Sequence

import can

from .stats import TickStats
from .ticker import TimerFd

DRAIN_LIMIT = 256  # frames read at one wake-up at most

Listener = Callable[[can.Message], None]


def scaled_clock(time_scale: float) -> Callable[[], float]:
    """Seconds of a clock that runs ``time_scale`` times slower than CLOCK_MONOTONIC."""
    if time_scale == 1.0:
        return time.monotonic
    return lambda: time.monotonic() / time_scale


def drain(bus: can.BusABC, handle: Listener, limit: int = DRAIN_LIMIT) -> None:
    """Read every frame already waiting on ``bus`` before a wake-up acts on its inputs.

    The Notifier takes one frame per loop iteration, so after any delay the timer and a
    backlog of frames are ready together; without this a tick would sample stale inputs
    while fresh ones sit in the socket. ``limit`` keeps a babbling bus from starving it.
    """
    for _ in range(limit):
        try:
            msg = bus.recv(0)
        except (can.CanError, OSError):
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

    def arm(self, at: float, period: float = 0.0) -> None:
        """Wake at clock time ``at``, then every ``period`` clock seconds (0: once)."""
        assert self.timer is not None
        self.timer.arm(at * self.time_scale, period * self.time_scale)

    def record(self, stats: TickStats, due: float, woke: float, missed: int) -> float:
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
                    last_word: Callable[[], None] | None = None) -> None:
        """Run until ``stop()`` or a signal: ``start`` arms the timer, ``on_timer`` runs
        at each expiry, ``last_word`` after the timer stopped and before the buses' readers
        do (the daemon's shutdown frames)."""
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGTERM, signal.SIGINT):
            # outside the main thread (in-process tests) the caller drives stop()
            with contextlib.suppress(ValueError, RuntimeError):
                loop.add_signal_handler(sig, on_signal or (lambda _name: self.stop()),
                                        signal.Signals(sig).name)
        notifiers = [can.Notifier(bus, listeners, loop=loop) for bus, listeners in buses]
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
