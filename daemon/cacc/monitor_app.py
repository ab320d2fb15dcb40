"""``cacc monitor``'s terminal UI (textual): the platoon's table, the string-stability line,
the mode changes, a vehicle's detail; fed live from the buses or by a recording's replay
clock. Loaded only by the command (the ``monitor`` extra): the daemon never imports it.

Keys: q quits, p pauses (a replay's clock; live, the screen), s steps a paused replay by
0.1 s, t switches the trace between acceleration, spacing and spacing error, up and down
select a vehicle, d shows the selected vehicle's every decoded signal.

The vehicles' table is one text block redrawn as a whole: textual's DataTable renders each
of its cells as a widget of its own, which cost most of the monitor's CPU at 5 Hz.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from typing import ClassVar

import can
from rich.text import Text
from textual.app import App, ComposeResult
from textual.binding import Binding, BindingType
from textual.widgets import Footer, RichLog, Static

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

REFRESH = 0.5  # s between screen updates: 2 Hz, as top and watch; a redraw is what costs
# s between reads of the buses: a wake-up per burst would cost more than the frames; the
# relay keeps 1024 frames a reader (1.4 s of one vehicle), a SocketCAN socket some hundreds
READ = 0.25
REPLAY_READ = 0.05  # s between a replay clock's readings: its end and a step show at once
MIN_SIZE = (100, 16)  # columns, lines the screen needs
# characters a column may take at most, the rest cut to "…": a long code, or the OFF
# state's five fault bits, would push the trace off the screen for the rest of the run
MAX_WIDTH = {"reason": 16}  # "RADAR_TIMEOUT", "RADAR TAKEOVER" whole
STEP = 0.1  # s of recording a step hands out

Source = Callable[[], list[Frame]]  # the frames that arrived since it was last asked
Reader = Callable[[], list[Frame]]  # one bus's


def replay_source(clock: ReplayClock, wall: Callable[[], float] = time.monotonic) -> Source:
    return lambda: clock.advance(wall())


def bus_reader(bus: can.BusABC, name: str) -> Reader:
    """What a python-can bus holds, each frame tagged ``name``: the socket's queue (or the
    interface's) keeps the frames between two reads."""
    def read() -> list[Frame]:
        out: list[Frame] = []
        while (msg := bus.recv(0)) is not None:
            if not (msg.is_error_frame or msg.is_remote_frame):
                out.append((name, float(msg.timestamp), msg.arbitration_id, bytes(msg.data)))
        return out
    return read


class Readers:
    """The live source: every bus's reader asked in turn each READ seconds. A bus that
    fails (its interface went down, the bench's relay closed) stops alone and is named in
    ``lost``, one line, never a traceback. Added and removed on the UI's loop."""

    def __init__(self) -> None:
        self.readers: dict[str, Reader] = {}
        self.lost: list[str] = []

    def __call__(self) -> list[Frame]:
        frames: list[Frame] = []
        for name, read in list(self.readers.items()):
            try:
                frames += read()
            except (can.CanError, OSError) as err:
                del self.readers[name]
                self.lost.append(f"{name}: receive failed ({err}); its row stops here")
        frames.sort(key=_stamp)  # each bus's in order: merging runs is linear
        return frames


def _stamp(frame: Frame) -> float:
    return frame[1]


class MonitorApp(App[None]):
    CSS = ("#head, #ratios { height: 1; } #vehicles { height: auto; max-height: 60%; } "
           "#head, #ratios, #vehicles { text-wrap: nowrap; text-overflow: clip; } "
           "RichLog { height: 1fr; }")
    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("q", "quit", "quit"), Binding("p", "pause", "pause"),
        Binding("s", "step", "step"), Binding("t", "trace", "trace"),
        Binding("up", "select(-1)", "select", show=False, priority=True),
        Binding("down", "select(1)", "select", priority=True),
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
        self.selected = 0  # the vehicle whose detail ``d`` shows
        self.rows: dict[str, tuple[str, ...]] = {}  # the table's cells as last drawn
        self._widths = [len(c) for c in COLUMNS]  # only grow: the columns do not jump
        self._drawn: dict[str, str] = {}  # each line or block's text as last drawn

    def compose(self) -> ComposeResult:
        yield Static(id="head")
        yield Static(id="vehicles")
        yield Static(id="ratios")
        yield RichLog(id="changes", max_lines=500)
        yield Footer()

    def on_mount(self) -> None:
        if self._start is not None:  # e.g. the bench's run, in a thread of its own
            self._start(asyncio.get_running_loop())
        self._widths[COLUMNS.index("trace")] = TRACE_WIDTH
        self.set_interval(READ if self.clock is None else REPLAY_READ, self.read)
        self.set_interval(REFRESH, self._render)
        self.update_view()

    @property
    def lost(self) -> list[str]:
        """The buses that failed on receive, one line each."""
        return self.source.lost if isinstance(self.source, Readers) else []

    def read(self) -> None:
        if not (self.paused and self.clock is None):  # live and paused: the screen holds
            self._feed(self.source())

    def update_view(self) -> None:
        self.read()
        self._render()

    def _feed(self, frames: list[Frame]) -> None:
        for channel, t, fid, data in frames:
            if self._t0 is None:
                self._t0 = t
            self.view.on_frame(channel, t, fid, data)

    def _render(self) -> None:
        w, h = self.size
        if w < MIN_SIZE[0] or h < MIN_SIZE[1]:
            self._put("#head", f"terminal too small: {w}x{h}, the monitor needs "
                               f"{MIN_SIZE[0]}x{MIN_SIZE[1]}")
        else:
            self._put("#head", self._head_line())
        self.rows = {name: vehicle_row(self.view.vehicles[name], self.view.now, self.trace)
                     for name in self.view.channels}
        self._put("#vehicles", self._table())
        self._put("#ratios", ratios_line(self.view))
        log = self.query_one("#changes", RichLog)
        for c in self.view.changes[self._shown_changes:]:
            log.write(change_line(c, self._t0 or c.t))
        self._shown_changes = len(self.view.changes)

    def _put(self, widget: str, text: str) -> None:
        """A line or block of the screen, redrawn only when its text changed, and laid out
        again only when its number of lines did (a layout costs more than the drawing)."""
        old = self._drawn.get(widget)
        if old == text:
            return
        self._drawn[widget] = text
        lines = text.count("\n")
        content = Text(text, no_wrap=True, overflow="crop")
        if widget == "#vehicles":  # the header bold, the selected vehicle reversed
            content = Text("\n", no_wrap=True, overflow="crop").join(
                Text(line, style="bold" if k == 0 else "reverse" if k == self.selected + 1
                     else "") for k, line in enumerate(text.split("\n")))
        self.query_one(widget, Static).update(
            content, layout=old is None or old.count("\n") != lines)

    def _table(self) -> str:
        """The header and one line per vehicle."""
        for cells in self.rows.values():
            self._widths = [max(w, min(len(c), MAX_WIDTH.get(name, len(c))))
                            for w, c, name in zip(self._widths, cells, COLUMNS, strict=True)]
        return "\n".join([_line(COLUMNS, self._widths),
                          *(_line(cells, self._widths) for cells in self.rows.values())])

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

    def action_select(self, step: int) -> None:
        self.selected = (self.selected + step) % len(self.view.channels)
        self._drawn.pop("#vehicles", None)  # the same text, another line reversed
        self._render()

    def action_detail(self) -> None:
        name = self.view.channels[self.selected]
        log = self.query_one("#changes", RichLog)
        for line in detail_lines(self.view.vehicles[name]):
            log.write(line)


def _line(cells: tuple[str, ...], widths: list[int]) -> str:
    return " " + "  ".join((c if len(c) <= w else c[:w - 1] + "…").ljust(w)
                           for c, w in zip(cells, widths, strict=True))

