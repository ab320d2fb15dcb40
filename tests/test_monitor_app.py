"""``cacc monitor``'s terminal UI driven headless (textual's pilot) over a recorded run: what
the screen shows (the vehicle's mode, the mode change with its causes in the log pane, the
counters after a corrupted frame), and what the keys do (pause, step, trace, detail, quit);
a terminal too small says so."""

from __future__ import annotations

import asyncio
import dataclasses
from collections.abc import Awaitable, Callable
from pathlib import Path

import pytest
from textual.widgets import DataTable, RichLog, Static

from cacc.contract import CaccStatus, Codec, RadarTarget
from cacc.modes import Mode
from cacc.monitor_app import MonitorApp, replay_source
from cacc.monitor_text import COLUMNS
from cacc.platoon_view import PlatoonView
from cacc.recording import Frame, ReplayClock, merged

from .conftest import ROOT

LOG = ROOT / "tests" / "data" / "experiment-2-vcan1.log.gz"
CODEC = Codec()


def drive(frames: list[Frame], channels: list[str], speed: float,
          steps: Callable[[MonitorApp, object], Awaitable[None]],
          size: tuple[int, int] = (180, 40)) -> MonitorApp:
    clock = ReplayClock(frames, speed=speed)
    app = MonitorApp(PlatoonView(channels), replay_source(clock), clock)

    async def run() -> None:
        async with app.run_test(size=size) as pilot:
            await pilot.pause(0.5)
            await steps(app, pilot)

    asyncio.run(run())
    return app


def cell(app: MonitorApp, vehicle: str, column: str) -> str:
    table = app.query_one("#vehicles", DataTable)
    return str(table.get_row(vehicle)[COLUMNS.index(column)])


def head(app: MonitorApp) -> str:
    return str(app.query_one("#head", Static).render())


def pane(app: MonitorApp) -> str:
    return "\n".join(str(line.text) for line in app.query_one("#changes", RichLog).lines)


def test_a_recorded_run_shows_its_mode_and_its_changes():
    async def steps(app: MonitorApp, pilot: object) -> None:
        await pilot.pause(0.5)  # type: ignore[attr-defined]
        assert cell(app, "vcan1", "mode") == "CACC"
        assert "vcan1  STANDBY → CACC" in pane(app) and "vcan1  – → STANDBY" in pane(app)
        assert cell(app, "vcan1", "bad") == "0" and cell(app, "vcan1", "spacing m") != "–"
        assert "replay at 1000x, at the end" in head(app)

    drive(merged([LOG]), ["vcan1"], speed=1000.0, steps=steps)


def corrupted_radar_run() -> list[Frame]:
    """A status in CACC, good radar frames, one with its CRC broken, then SAFE_STOP."""
    target = RadarTarget(target_valid=True, spacing=19.0, rel_speed=0.0)
    status = CaccStatus(mode=int(Mode.CACC), takeover_request=False, fault_radar=False,
                        fault_wheel_speed=False, fault_imu=False, fault_v2v_stale=False,
                        fault_v2v_implausible=False, fault_hmi=False, fault_deadline=False,
                        fault_send=False, fault_internal=False, wake_lateness_p99=0.4,
                        compute_p99=0.2, overrun_count=0, rx_count=0)
    rid, sid = CODEC.frame_id("RADAR_TARGET"), CODEC.frame_id("CACC_STATUS")
    out: list[Frame] = [("vcan1", 0.0, sid, CODEC.encode("CACC_STATUS", status, 0))]
    for k in range(1, 4):
        data = CODEC.encode("RADAR_TARGET", target, k)
        out.append(("vcan1", k / 100, rid, bytes([data[0] ^ 0x5A]) + data[1:] if k == 2
                    else data))
    stop = dataclasses.replace(status, mode=int(Mode.SAFE_STOP), fault_radar=True,
                               takeover_request=True)
    out.append(("vcan1", 0.05, sid, CODEC.encode("CACC_STATUS", stop, 1)))
    return out


def test_a_corrupted_frame_is_counted_and_the_change_names_its_causes():
    async def steps(app: MonitorApp, pilot: object) -> None:
        await pilot.pause(0.3)  # type: ignore[attr-defined]
        assert cell(app, "vcan1", "bad") == "1" and cell(app, "vcan1", "mode") == "SAFE_STOP"
        assert cell(app, "vcan1", "causes") == "RADAR TAKEOVER"
        assert "CACC → SAFE_STOP (RADAR TAKEOVER)" in pane(app)

    drive(corrupted_radar_run(), ["vcan1"], speed=1000.0, steps=steps)


def test_pause_step_trace_and_detail():
    frames = merged([LOG])

    async def steps(app: MonitorApp, pilot: object) -> None:
        p = pilot
        await p.press("p")  # type: ignore[attr-defined]
        assert app.clock is not None and app.clock.paused
        held = app.clock.position
        await p.pause(0.4)  # type: ignore[attr-defined]
        assert app.clock.position == held  # paused: nothing more arrives
        await p.press("s")  # type: ignore[attr-defined]
        assert app.clock.position > held  # a step hands out the next 0.1 s
        await p.press("t")  # type: ignore[attr-defined]
        assert app.trace == "spacing"
        await p.press("d")  # type: ignore[attr-defined]
        await p.pause(0.1)  # type: ignore[attr-defined]
        assert "vcan1: RADAR_TARGET:" in pane(app)
        await p.press("q")  # type: ignore[attr-defined]

    drive(frames, ["vcan1"], speed=1.0, steps=steps)


def test_a_terminal_too_small_says_so():
    async def steps(app: MonitorApp, pilot: object) -> None:
        await pilot.pause(0.3)  # type: ignore[attr-defined]
        assert "terminal too small: 60x12" in head(app)

    drive(merged([LOG]), ["vcan1"], speed=1000.0, steps=steps, size=(60, 12))


def test_bad_input_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    from cacc.cli.main import main

    bad = tmp_path / "x.log"
    bad.write_text("this is not candump\n")
    assert main(["monitor", "--log", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a candump -L recording" in err[0], err
    assert main(["monitor"]) == 2
    assert "give --channel CH (live) or --log FILE" in capsys.readouterr().err
