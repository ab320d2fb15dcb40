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
from textual.widgets import RichLog, Static

from cacc.contract import CaccStatus, Codec, ModeChangeFrame, RadarTarget
from cacc.modes import Code, Mode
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
    """A vehicle's cell as last drawn, checked against the line the screen shows."""
    value = app.rows[vehicle][COLUMNS.index(column)]
    drawn = str(app.query_one("#vehicles", Static).render()).splitlines()
    line = next(ln for ln in drawn if ln.split()[0] == vehicle)
    assert f" {value} " in f"{line} ", (value, line)
    return value


def head(app: MonitorApp) -> str:
    return str(app.query_one("#head", Static).render())


def pane(app: MonitorApp) -> str:
    return "\n".join(str(line.text) for line in app.query_one("#changes", RichLog).lines)


def test_a_recorded_run_shows_its_mode_and_its_changes():
    async def steps(app: MonitorApp, pilot: object) -> None:
        await pilot.pause(0.5)  # type: ignore[attr-defined]
        assert cell(app, "vcan1", "mode") == "CACC"
        # the recording has the daemon's reason codes (CACC_MODE_CHANGE) from its first frame
        assert "vcan1  – → OFF" in pane(app)
        assert "vcan1  OFF → STANDBY  INPUTS_VALID" in pane(app)
        assert "vcan1  STANDBY → CACC  DRIVER_ENGAGE" in pane(app)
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
    change = ModeChangeFrame(mode=int(Mode.SAFE_STOP), old_mode=int(Mode.CACC),
                             code=CODEC.code_number(Code.RADAR_INVALID), change_count=3)
    mid = CODEC.frame_id("CACC_MODE_CHANGE")
    out.append(("vcan1", 0.05, mid, CODEC.encode("CACC_MODE_CHANGE", change, 0)))
    out.append(("vcan1", 0.05, sid, CODEC.encode("CACC_STATUS", stop, 1)))
    out.append(("vcan1", 0.15, mid, CODEC.encode("CACC_MODE_CHANGE", change, 1)))  # repeated
    return out


def test_a_corrupted_frame_is_counted_and_the_change_names_its_code_and_causes():
    async def steps(app: MonitorApp, pilot: object) -> None:
        await pilot.pause(0.3)  # type: ignore[attr-defined]
        assert cell(app, "vcan1", "bad") == "1" and cell(app, "vcan1", "mode") == "SAFE_STOP"
        assert cell(app, "vcan1", "reason") == "RADAR_INVALID"  # the daemon's code
        assert "CACC → SAFE_STOP  RADAR_INVALID (RADAR TAKEOVER)" in pane(app)
        assert pane(app).count("SAFE_STOP") == 1  # the repeat is not another change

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
        assert "vcan1: RADAR_TARGET:" in pane(app)  # its counts
        for line in ("vcan1: input RADAR_TARGET: target_valid=True, spacing=",
                     "vcan1: input WHEEL_SPEED: ", "vcan1: input IMU_ACCEL: ",
                     "vcan1: input V2V_IN: ", "vcan1: input DRIVER_HMI: "):
            assert line in pane(app), line  # every decoded signal, by role
        await p.press("q")  # type: ignore[attr-defined]

    drive(frames, ["vcan1"], speed=1.0, steps=steps)


def test_up_and_down_select_the_vehicle_whose_detail_d_shows():
    frames = merged([LOG])
    one = [f for f in frames if f[1] < frames[0][1] + 2.0]
    frames = sorted(one + [("vcan2", t, fid, data) for _c, t, fid, data in one],
                    key=lambda f: f[1])

    async def steps(app: MonitorApp, pilot: object) -> None:
        p = pilot
        await p.pause(0.2)  # type: ignore[attr-defined]
        await p.press("down")  # type: ignore[attr-defined]
        assert app.selected == 1
        await p.press("d")  # type: ignore[attr-defined]
        await p.pause(0.1)  # type: ignore[attr-defined]
        assert "vcan2: RADAR_TARGET:" in pane(app) and "vcan1: RADAR_TARGET:" not in pane(app)
        assert "vcan2: output ACC_SETPOINT: mode=" in pane(app)
        assert "vcan2: output CACC_STATUS: mode=" in pane(app)
        await p.press("up", "up")  # type: ignore[attr-defined]
        assert app.selected == 1  # it wraps: two vehicles, two steps up is where it was

    drive(frames, ["vcan1", "vcan2"], speed=1000.0, steps=steps)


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
    assert main(["monitor", "--channel", "nosuch0", "--interface", "nosuchinterface"]) == 1
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "cannot open nosuchinterface channel nosuch0" in err, err


def test_live_buses_are_read_and_one_that_fails_stops_alone():
    """Two python-can buses (the virtual interface): frames on one reach its row; the other
    is shut down under the monitor and is named once in the head line, never a traceback."""
    import can

    from cacc.monitor_app import Readers, bus_reader

    send = can.Bus(interface="virtual", channel="m1")
    good, gone = can.Bus(interface="virtual", channel="m1"), can.Bus(interface="virtual",
                                                                   channel="m2")
    readers = Readers()
    readers.readers.update(vcan1=bus_reader(good, "vcan1"), vcan2=bus_reader(gone, "vcan2"))
    app = MonitorApp(PlatoonView(["vcan1", "vcan2"]), readers)
    target = RadarTarget(target_valid=True, spacing=21.5, rel_speed=0.0)

    async def run() -> None:
        async with app.run_test(size=(180, 40)) as pilot:
            for k in range(3):
                send.send(CODEC.message("RADAR_TARGET", CODEC.encode("RADAR_TARGET", target, k)))
            gone.shutdown()
            await pilot.pause(0.8)
            assert app.view.vehicles["vcan1"].counts["RADAR_TARGET"].frames == 3
            assert cell(app, "vcan1", "spacing m") == "21.50"
            assert len(app.lost) == 1 and app.lost[0].startswith("vcan2: receive failed")
            assert "lost: vcan2: receive failed" in head(app)
            assert list(readers.readers) == ["vcan1"]

    try:
        asyncio.run(run())
    finally:
        send.shutdown()
        good.shutdown()


def test_many_causes_are_cut_and_do_not_push_the_trace_off_the_screen():
    status = CaccStatus(mode=int(Mode.OFF), takeover_request=False, fault_radar=True,
                        fault_wheel_speed=True, fault_imu=True, fault_v2v_stale=True,
                        fault_v2v_implausible=False, fault_hmi=True, fault_deadline=False,
                        fault_send=False, fault_internal=False, wake_lateness_p99=0.4,
                        compute_p99=0.2, overrun_count=0, rx_count=0)
    sid = CODEC.frame_id("CACC_STATUS")
    frames: list[Frame] = [("vcan1", 0.0, sid, CODEC.encode("CACC_STATUS", status, 0))]

    async def steps(app: MonitorApp, pilot: object) -> None:
        await pilot.pause(0.3)  # type: ignore[attr-defined]
        assert app.rows["vcan1"][COLUMNS.index("reason")] == "RADAR WHEEL_SPEED IMU V2V_STALE HMI"
        header, line = str(app.query_one("#vehicles", Static).render()).splitlines()[:2]
        assert " RADAR WHEEL_SPE…  – " in line  # cut to its column
        assert header.index("spacing m") - header.index("reason") == 16 + 2

    drive(frames, ["vcan1"], speed=1000.0, steps=steps)
