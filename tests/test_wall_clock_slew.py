"""A wall clock slewed during a run (a virtual machine's clock catching up after its host
paused it: 0.5 % was seen here) moves no stamp against the scenario's ticks: the report
maps wall stamps through the HIL's pair for each scenario second, not through its start's
alone, which would carry the slew's whole drift (150 ms by the end of 30 s) into every
later stamp and put a machine freeze next to the wrong moment."""

from __future__ import annotations

import can
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cacc.contract import AccelSetpoint, Codec, RadarTarget
from cacc.modes import Mode
from cacc.scenario import load_scenario
from cacc_hil.platform import load
from cacc_hil.platform.clockmap import ClockMap
from cacc_hil.report.forensics import hiccups
from cacc_hil.report.parse import clock_map
from cacc_hil.run import BenchRun

from .reporttools import daemon_log

T0 = 1_000_000.0  # wall time of scenario t = 0
SLEW = 0.005  # the wall clock runs 0.5 % fast...
SLEW_FROM = 3.0  # ...from this scenario second on
DURATION = 55.0  # experiment-2's
CODEC = Codec()


def wall(t: float | np.ndarray, k: float = 1.0) -> float | np.ndarray:
    """The slewed wall clock at scenario time ``t`` (time scale ``k``)."""
    return T0 + k * (t + SLEW * np.maximum(0.0, np.asarray(t) - SLEW_FROM))


def hil_lines(k: float = 1.0, progress: bool = True) -> list[str]:
    lines = [f"event=started wall={wall(0.0, k):.6f} mono=100.0"]
    if progress:
        lines += [f"event=progress t={s} duration={DURATION:g} wall={wall(float(s), k):.6f}"
                  for s in range(int(DURATION) + 1)]
    return lines


@pytest.mark.parametrize("k", [1.0, 12.0])
@given(t=st.floats(-1.0, DURATION))
def test_a_stamp_maps_back_to_its_scenario_time(k, t):
    cm = ClockMap.of(hil_lines(k), k)
    assert cm is not None
    assert cm.to_scenario(float(wall(t, k))) == pytest.approx(t, abs=1e-6)
    assert cm.to_wall(t) == pytest.approx(float(wall(t, k)), abs=1e-6 * k)


def test_through_the_start_alone_the_slew_drifts():
    start_only = ClockMap.of(hil_lines(progress=False), 1.0)
    assert start_only is not None
    drift = DURATION - start_only.to_scenario(float(wall(DURATION)))
    assert drift == pytest.approx(-SLEW * (DURATION - SLEW_FROM), rel=1e-6)  # 260 ms


def test_a_step_back_of_the_wall_clock_keeps_the_map_monotonic():
    lines = ["event=started wall=100.0 mono=0.0", "event=progress t=1 duration=3 wall=101.0",
             "event=progress t=2 duration=3 wall=100.5", "event=progress t=3 duration=3 "
             "wall=102.5"]
    cm = ClockMap.of(lines, 1.0)
    assert cm is not None
    assert list(cm.wall) == [100.0, 101.0, 101.0, 102.5]
    walls = [cm.to_wall(t) for t in np.linspace(-1, 4, 51)]
    assert walls == sorted(walls)


def recording(path) -> None:  # type: ignore[no-untyped-def]
    """The radar frames and setpoints of the whole run every 10 ms, no gap, stamped by
    the slewed wall clock."""
    frames = []
    for name, value in (("RADAR_TARGET", RadarTarget(True, 20, 0)),
                        ("ACC_SETPOINT", AccelSetpoint(Mode.CACC, True, False, 0.0))):
        for j in range(int(DURATION * 100)):
            frames.append(can.Message(
                timestamp=float(wall(j * 0.01)), arbitration_id=CODEC.frame_id(name),
                is_extended_id=False, data=CODEC.encode(name, value, j)))
    w = can.CanutilsLogWriter(path, channel="vcan1")
    for m in sorted(frames, key=lambda m: m.timestamp):
        w.on_message_received(m)
    w.stop()


def samples() -> list[load.MachineSample]:
    """The load monitor's samples (stamped by the same wall clock): a quiet machine."""
    out, idle, t = [], 0.0, -1.0
    while t < DURATION + 1.0:
        idle += 0.05 * load.CPUS * 0.9
        out.append(load.MachineSample(float(wall(t)), idle, 0.0, None, {"hil": 0.0}))
        t += 0.05
    return out


@pytest.mark.parametrize("progress", [True, False])
def test_a_freeze_late_in_a_slewed_run_explains_the_slot_it_delayed(tmp_path, progress):
    late_at = 50.0  # scenario s: a HIL slot went out 40 ms late, the machine froze then
    log = tmp_path / "vcan1.log"
    recording(log)
    sc = load_scenario("experiment-2")
    run = BenchRun(sc, tmp_path, "cacc-relay", ["vcan1"], logs=[log],
                   hil_events=[*hil_lines(progress=progress),
                               f"event=stall t={late_at:.3f} ms=40.0 slots=4 gc_ms=0.0"],
                   load=samples())
    run.freezes = [(float(wall(late_at)) - 0.04, float(wall(late_at)) - 0.001)]
    assert clock_map(run) is not None
    [slip] = hiccups(run, {"vcan1": daemon_log()})
    assert slip.source == "HIL publication" and slip.t == late_at
    if progress:
        assert slip.cause == load.FROZE  # a platform stall: the run is made again
    else:  # mapped through the start alone, the freeze sits 235 ms from its slot
        assert slip.cause != load.FROZE
