"""``cacc monitor``'s terminal UI (textual): the platoon's table, the string-stability line,
the mode changes, a vehicle's detail; fed live from the buses or by a recording's replay
clock. Loaded only by the command (the ``monitor`` extra): the daemon never imports it.

Keys: q quits, p pauses (a replay's clock; live, the screen), s steps a paused replay by
0.1 s, t switches the trace between acceleration and spacing, d shows the selected vehicle's
every decoded value.
"""

from __future__ import annotations

import asyncio
import time
from collections import deque
from collections.abc import Callable
from typing import ClassVar

import can
from textual.app import App, ComposeResult
from textual.binding import Binding, BindingType
from textual.widgets import DataTable, Footer, RichLog, Static

from .busfd import descriptor
from .monitor_text import (
    COLUMNS,
    TRACE_WIDTH,
    TRACES,
    change_line,
    detail_lines,
    ratios_line,
    vehicle_row,
)
from .platoon_view import PlatoonView
from .recording import Frame, ReplayClock

REFRESH = 0.2  # s between screen updates: 5 Hz is what an eye reads, and cheap
MIN_SIZE = (100, 16)  # columns, lines the screen needs
STEP = 0.1  # s of recording a step hands out

Source = Callable[[], list[Frame]]  # the frames that arrived since it was last asked


def replay_source(clock: ReplayClock, wall: Callable[[], float] = time.monotonic) -> Source:
    return lambda: clock.advance(wall())


def attach(bus: can.BusABC, name: str, queue: deque[Frame],
           loop: asyncio.AbstractEventLoop, lost: list[str]) -> Callable[[], None]:
    """Read ``bus`` on ``loop`` into ``queue``, each frame tagged ``name``; returns the
    detach. Every wake-up drains what the socket holds. A bus that fails on receive (its
    interface went down, the bench's relay closed) stops alone and is named in ``lost``,
    one line, never a traceback. A bus with no descriptor is read by a Notifier on the loop.
    """
    def take(msg: can.Message) -> None:
        if not (msg.is_error_frame or msg.is_remote_frame):
            queue.append((name, float(msg.timestamp), msg.arbitration_id, bytes(msg.data)))

    fd = descriptor(bus)
    if fd is None:
        notifier = can.Notifier(bus, [take], loop=loop)
        return lambda: notifier.stop(timeout=1.0)

    def drain() -> None:
        try:
            while (msg := bus.recv(0)) is not None:
                take(msg)
        except (can.CanError, OSError) as err:
            loop.remove_reader(fd)
            lost.append(f"{name}: receive failed ({err}); its row stops here")

    def detach() -> None:
        loop.remove_reader(fd)

    loop.add_reader(fd, drain)
    return detach


def live_source(queue: deque[Frame]) -> Source:
    """What a Notifier's listener appended since the last call."""
    def drain() -> list[Frame]:
        out = []
        while queue:
            out.append(queue.popleft())
        return out
    return drain


class MonitorApp(App[None]):
    CSS = "DataTable { height: auto; max-height: 60%; } RichLog { height: 1fr; }"
    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("q", "quit", "quit"), Binding("p", "pause", "pause"),
        Binding("s", "step", "step"), Binding("t", "trace", "trace"),
        Binding("d", "detail", "detail")]

    def __init__(self, view: PlatoonView, source: Source, clock: ReplayClock | None = None,
                 title: str = "cacc monitor",
                 start: Callable[[asyncio.AbstractEventLoop], None] | None = None) -> None:
        super().__init__()
        self.view, self.source, self.clock, self._start = view, source, clock, start
        self.title = title
        self.paused = False
        self.trace = TRACES[0]
        self._shown_changes = 0
        self._t0: float | None = None
        self.lost: list[str] = []  # buses that failed on receive, one line each

    def compose(self) -> ComposeResult:
        yield Static(id="head")
        yield DataTable(id="vehicles", cursor_type="row")
        yield Static(id="ratios")
        yield RichLog(id="changes", max_lines=500)
        yield Footer()

    def on_mount(self) -> None:
        if self._start is not None:  # live: the buses' Notifier on this loop
            self._start(asyncio.get_running_loop())
        table = self.query_one("#vehicles", DataTable)
        for name in COLUMNS:  # the trace as wide as it is drawn, the rest as their text
            table.add_column(name, width=TRACE_WIDTH if name == "trace" else None)
        for name in self.view.channels:
            table.add_row(*vehicle_row(self.view.vehicles[name], self.view.now), key=name)
        self.set_interval(REFRESH, self.update_view)
        self.update_view()

    def update_view(self) -> None:
        if not (self.paused and self.clock is None):  # live and paused: the screen holds
            self._feed(self.source())
        self._render()

    def _feed(self, frames: list[Frame]) -> None:
        for channel, t, fid, data in frames:
            if self._t0 is None:
                self._t0 = t
            self.view.on_frame(channel, t, fid, data)

    def _render(self) -> None:
        w, h = self.size
        head = self.query_one("#head", Static)
        if w < MIN_SIZE[0] or h < MIN_SIZE[1]:
            head.update(f"terminal too small: {w}x{h}, the monitor needs "
                        f"{MIN_SIZE[0]}x{MIN_SIZE[1]}")
        else:
            head.update(self._head_line())
        table = self.query_one("#vehicles", DataTable)
        for name in self.view.channels:
            cells = vehicle_row(self.view.vehicles[name], self.view.now, self.trace)
            for col, cell in zip(table.columns, cells, strict=True):
                table.update_cell(name, col, cell)
        self.query_one("#ratios", Static).update(ratios_line(self.view))
        log = self.query_one("#changes", RichLog)
        for c in self.view.changes[self._shown_changes:]:
            log.write(change_line(c, self._t0 or c.t))
        self._shown_changes = len(self.view.changes)

    def _head_line(self) -> str:
        state = "paused" if self.paused else "live" if self.clock is None else \
            f"replay at {self.clock.speed:g}x" + (", at the end" if self.clock.done else "")
        t = 0.0 if self._t0 is None else self.view.now - self._t0
        lost = f"; lost: {'; '.join(self.lost)}" if self.lost else ""
        return (f"{self.title}: {len(self.view.channels)} vehicles, t = {t:.2f} s, {state}; "
                f"trace: {self.trace}; frames of no vehicle: {self.view.unknown}{lost}")

    def action_pause(self) -> None:
        self.paused = not self.paused
        if self.clock is not None:
            self.clock.paused = self.paused

    def action_step(self) -> None:
        if self.clock is not None and self.paused:
            self._feed(self.clock.step(STEP))
            self._render()

    def action_trace(self) -> None:
        self.trace = TRACES[(TRACES.index(self.trace) + 1) % len(TRACES)]
        self._render()

    def action_detail(self) -> None:
        table = self.query_one("#vehicles", DataTable)
        name = self.view.channels[table.cursor_row]
        log = self.query_one("#changes", RichLog)
        for line in detail_lines(self.view.vehicles[name]):
            log.write(line)
