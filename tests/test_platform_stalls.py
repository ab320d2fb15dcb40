"""The bench report's platform-stall rule, on a synthetic recording.

An input timeout in a fault-free run counts as the machine's doing only where the machine
measurably froze (an HIL stall or a gap in the recorded sensor frames) at that moment; a
timeout with no such hiccup nearby stays a failure.
"""

from __future__ import annotations

import can

from cacc.contract import Codec, RadarTarget
from cacc.scenario import load_scenario
from cacc_hil.bench import BenchRun
from cacc_hil.report import platform_stalls

T0 = 1_000_000.0  # wall time of scenario t = 0
CODEC = Codec()


def recording(path, gaps: dict[float, float]) -> None:
    w = can.CanutilsLogWriter(path, channel="vcan1")
    t, k = 0.0, 0
    while t < 10.0:
        w.on_message_received(can.Message(
            timestamp=T0 + t, arbitration_id=CODEC.frame_id("RADAR_TARGET"),
            is_extended_id=False, data=CODEC.encode("RADAR_TARGET", RadarTarget(True, 20, 0), k)))
        t += gaps.get(round(t, 2), 0.01)
        k += 1
    w.stop()


def daemon(reason: str, at: float) -> dict:
    return {"vcan1": {"longest_stall": 0, "mode_changes": [
        {"tick": 1, "from": "CACC", "to": "SAFE_STOP", "reason": reason, "wall": T0 + at}]}}


def run_with(tmp_path, gaps, hil_lines) -> BenchRun:
    log = tmp_path / "vcan1.log"
    recording(log, gaps)
    return BenchRun(load_scenario("experiment-2"), tmp_path, "remote", ["vcan1"], logs=[log],
                    hil_events=[f"event=started wall={T0}", *hil_lines])


def test_timeout_during_an_hil_stall_is_a_platform_stall(tmp_path):
    run = run_with(tmp_path, {4.85: 0.033}, ["event=stall t=4.850 steps=23 gc_ms=0.0"])
    stalls = platform_stalls(run, daemon("radar timeout (55 ms)", 4.95))
    assert [s["source"] for s in stalls] == [
        "caccd vcan1: radar timeout (55 ms) during a hiccup"]


def test_long_sensor_gap_is_a_platform_stall_by_itself(tmp_path):
    run = run_with(tmp_path, {3.0: 0.08}, [])
    stalls = platform_stalls(run, {"vcan1": {"longest_stall": 0, "mode_changes": []}})
    assert stalls and stalls[0]["ms"] == 80.0 and stalls[0]["t"] == 3.0


def test_timeout_without_a_hiccup_stays_a_failure(tmp_path):
    run = run_with(tmp_path, {4.85: 0.033}, ["event=stall t=4.850 steps=23 gc_ms=0.0"])
    assert platform_stalls(run, daemon("radar timeout (55 ms)", 8.0)) == []


def test_small_stalls_do_not_excuse_anything(tmp_path):
    run = run_with(tmp_path, {}, ["event=stall t=4.850 steps=12 gc_ms=0.0"])
    assert platform_stalls(run, daemon("radar timeout (55 ms)", 4.9)) == []
