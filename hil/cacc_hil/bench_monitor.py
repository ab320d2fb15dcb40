"""``cacc bench --monitor``: the bench's run with ``cacc monitor`` on its buses, in place of
the progress bar.

The run goes on in a worker thread exactly as without the monitor; the terminal UI takes
the main thread. Once the bench's buses are up (``run_bench``'s ``on_buses``), the monitor
opens a reader of its own on each vehicle's channels (on a vehicle profile all of them: the
car's own frames are decoded through the profile): on the relay a read-only tap
(``cacc_hil.bus.tap``), read in bulk four times a second; on kernel vcan a python-can bus,
whose socket has its own queue. The relay hands a reader that falls behind fewer frames
(it counts them, ``relay_dropped``) and never makes the others wait. This process's CPU
then counts in the bench's figure (``monitor``). When the run ends the UI closes and the
report follows as without it.
"""

from __future__ import annotations

import asyncio
import contextlib
import importlib
import io
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import can

from cacc.extras import missing_extra
from cacc.platoon_view import PlatoonView
from cacc.recording import Frame
from cacc.scenario import Scenario
from cacc_hil.bus.tap import Tap
from cacc_hil.run import follower_buses
from cacc_hil.world.wiring import Wiring

OnBuses = Callable[[str, list[str], list[str]], Callable[[], None]]
RunOnce = Callable[[OnBuses, io.StringIO], Any]


def status_buses(sc: Scenario) -> list[str]:
    """Each follower's bus that carries its CACC_STATUS (vcanN on the default profile;
    on the sedan its V2V gateway's, vcanN-v2v), vehicle 1 first."""
    return [buses[Wiring.of(f.config).contract_on["CACC_STATUS"]]
            for f, buses in zip(sc.followers, follower_buses(sc), strict=True)]


@dataclass
class Opened:
    """One bus the monitor reads: its reader and how to close it."""

    read: Callable[[], list[Frame]]
    close: Callable[[], None]


def opened_reader(ui: Any, interface: str, channel: str, name: str) -> Opened:
    """On the relay a tap (``cacc_hil.bus.tap``: the waiting frames in one ``recv``); on
    any other interface a python-can bus of its own."""
    if interface == "cacc-relay":
        tap = Tap(channel, name)
        return Opened(tap.frames, tap.close)
    bus = can.Bus(interface=interface, channel=channel)
    return Opened(ui.bus_reader(bus, name), bus.shutdown)


def run_monitored(sc: Scenario, run_once: RunOnce,
                  headless: bool = False) -> tuple[Any, str, PlatoonView]:
    """``run_once(on_buses, say)`` in a worker thread under the monitor: (what it returned,
    what it said meanwhile, what the monitor saw). Raises what it raised. ``headless``: no
    terminal (the tests)."""
    try:
        ui = importlib.import_module("cacc.monitor_app")
    except ModuleNotFoundError as err:
        raise missing_extra("cacc bench --monitor", err) from None
    said = io.StringIO()
    result: dict[str, Any] = {}
    opened: list[Opened] = []
    view = PlatoonView([buses[0] for buses in follower_buses(sc)],
                       configs=[f.config for f in sc.followers])
    names = view.buses
    readers = ui.Readers()
    app = ui.MonitorApp(view, readers, title=f"cacc bench --monitor: {sc.name}",
                        start=lambda loop: worker(loop))

    def on_buses(interface: str, channels: list[str],
                 bus_names: list[str]) -> Callable[[], None]:
        mine = [(opened_reader(ui, interface, channel, name), name)
                for channel, name in zip(channels, bus_names, strict=True) if name in names]
        opened.extend(o for o, _n in mine)
        for o, name in mine:
            app.call_from_thread(readers.readers.__setitem__, name, o.read)

        def close() -> None:  # before the bench takes its buses down
            with contextlib.suppress(RuntimeError):  # the UI was quit already
                app.call_from_thread(lambda: [readers.readers.pop(n, None) for _o, n in mine])
        return close

    def work() -> None:
        try:
            result["value"] = run_once(on_buses, said)
        except BaseException as err:  # the main thread raises it once the UI is gone
            result["error"] = err
        finally:
            with contextlib.suppress(RuntimeError):  # the UI was quit before the run ended
                app.call_from_thread(app.exit)

    def worker(_loop: asyncio.AbstractEventLoop) -> None:
        threading.Thread(target=work, name="bench", daemon=True).start()

    try:
        app.run(headless=headless)
        while "value" not in result and "error" not in result:  # quit early: the run goes on
            threading.Event().wait(0.5)
    finally:
        for o in opened:
            o.close()
    if "error" in result:
        raise result["error"]
    return result["value"], said.getvalue(), view
