"""Why the bench slipped: a frozen machine (a platform stall, discarded) or an overload
(the bench's or another program's: a bench failure), on synthetic recordings and loads.

An input timeout in a fault-free run is put down to a slip only where one measurably
happened (an HIL publication sent late, a gap in the recorded sensor frames) at that
moment; a timeout with no such slip nearby stays a plain failure.
"""

from __future__ import annotations

import os
import signal
import time
from types import SimpleNamespace

import can
import pytest

from cacc.contract import AccelSetpoint, Codec, RadarTarget
from cacc.modes import Code, Mode
from cacc.scenario import load_scenario, scenario_dir
from cacc_hil.hil_records import DbwEvent
from cacc_hil.platform import load
from cacc_hil.report import acceptance
from cacc_hil.report.forensics import hiccups, missed_ticks, platform_stalls
from cacc_hil.report.tables import MissedTicks, OverrunAt
from cacc_hil.run import BenchRun

from .reporttools import daemon_log, mode

FAULTS = scenario_dir() / "faults"
T0 = 1_000_000.0  # wall time of scenario t = 0
CODEC = Codec()


FRAMES = {"RADAR_TARGET": RadarTarget(True, 20, 0),
          "ACC_SETPOINT": AccelSetpoint(Mode.CACC, True, False, 0.0)}


def recording(path, gaps: dict[float, float],
              setpoint_gaps: dict[float, float] | None = None) -> None:
    """10 s of the HIL's radar frames and the daemon's setpoints, every 10 ms but for
    ``gaps`` (radar) and ``setpoint_gaps``: scenario time -> the gap that follows it."""
    frames = []
    for name, skip in (("RADAR_TARGET", gaps), ("ACC_SETPOINT", setpoint_gaps or {})):
        t, k = 0.0, 0
        while t < 10.0:
            frames.append(can.Message(
                timestamp=T0 + t, arbitration_id=CODEC.frame_id(name), is_extended_id=False,
                data=CODEC.encode(name, FRAMES[name], k)))
            t += skip.get(round(t, 2), 0.01)
            k += 1
    w = can.CanutilsLogWriter(path, channel="vcan1")
    for m in sorted(frames, key=lambda m: m.timestamp):
        w.on_message_received(m)
    w.stop()


def machine(busy: float = 0.1, bench: float = 0.2, at: tuple[float, float] = (0.0, 0.0),
            busy_then: float = 0.1, bench_then: float = 0.2) -> list[load.MachineSample]:
    """Samples every 50 ms: ``busy`` of both CPUs and ``bench`` cores used by the bench,
    ``busy_then`` / ``bench_then`` within scenario times ``at``."""
    out, idle, mine, t = [], 0.0, 0.0, -1.0
    while t < 11.0:
        inside = at[0] <= t <= at[1]
        idle += 0.05 * load.CPUS * (1.0 - (busy_then if inside else busy))
        mine += 0.05 * (bench_then if inside else bench)
        out.append(load.MachineSample(T0 + t, idle, 0.0, None, {"hil": mine}))
        t += 0.05
    return out


def daemon(reason: str, at: float, code: Code = Code.RADAR_TIMEOUT) -> dict:
    return {"vcan1": daemon_log([mode("SAFE_STOP", code, T0 + at, reason)])}


def run_with(tmp_path, gaps, hil_lines, samples=None, setpoint_gaps=None,
             scenario="experiment-2") -> BenchRun:
    log = tmp_path / "vcan1.log"
    recording(log, gaps, setpoint_gaps)
    return BenchRun(load_scenario(scenario), tmp_path, "cacc-relay", ["vcan1"],
                    logs=[log], hil_events=[f"event=started wall={T0} mono=0.0", *hil_lines],
                    load=machine() if samples is None else samples)


NO_DAEMON_EVENTS: dict = {"vcan1": daemon_log()}
LATE_HIL = "event=stall t=4.850 ms=23.0 slots=2 gc_ms=0.0"


def test_timeout_while_the_machine_ran_nothing_is_a_platform_stall(tmp_path):
    run = run_with(tmp_path, {4.85: 0.033}, [LATE_HIL])
    stalls = platform_stalls(run, daemon("radar timeout (55 ms)", 4.95))
    assert [s.source for s in stalls] == [
        "caccd vcan1: radar timeout (55 ms) during a slip"]
    assert stalls[0].cause == load.FROZE


@pytest.mark.parametrize(("bench_then", "cause"), [(1.9, load.BENCH), (0.3, load.OTHER)])
def test_timeout_while_the_cpus_were_busy_is_an_overload_not_a_stall(tmp_path, bench_then,
                                                                     cause):
    samples = machine(at=(4.7, 5.0), busy_then=1.0, bench_then=bench_then)
    run = run_with(tmp_path, {4.85: 0.033}, [LATE_HIL], samples)
    d = daemon("radar timeout (55 ms)", 4.95)
    assert platform_stalls(run, d) == []
    severe = [h for h in hiccups(run, d) if h.severe]
    assert severe and {h.cause for h in severe} == {cause}


def test_long_sensor_gap_is_a_slip_by_itself(tmp_path):
    run = run_with(tmp_path, {3.0: 0.08}, [])
    stalls = platform_stalls(run, NO_DAEMON_EVENTS)
    assert stalls and stalls[0].ms == 80.0 and stalls[0].t == 3.0


def test_a_gap_in_the_setpoints_is_a_slip_by_itself(tmp_path):
    """The drive-by-wire's input: the daemon's setpoints, as recorded where they passed."""
    run = run_with(tmp_path, {}, [], setpoint_gaps={6.0: 0.045})
    stalls = platform_stalls(run, NO_DAEMON_EVENTS)
    assert [(s.source, s.t, s.ms) for s in stalls] == [("setpoints on vcan1", 6.0,
                                                                 45.0)]


def test_frames_recorded_out_of_time_order_are_no_gap(tmp_path):
    """On vcan, candump can get a frame stamped 18.8971 before one stamped 18.8785 (two
    CPUs' backlogs): the frames were 10 ms apart, not 37 ms (seen in the VM stage)."""
    run = run_with(tmp_path, {}, [])
    log = run.logs[0]
    lines = log.read_text().splitlines()
    sp = [j for j, line in enumerate(lines) if f" {CODEC.frame_id('ACC_SETPOINT'):03X}#" in line]
    a, b = sp[500], sp[503]
    lines[a], lines[b] = lines[b], lines[a]
    log.write_text("\n".join(lines) + "\n")
    assert hiccups(run, NO_DAEMON_EVENTS) == []


def test_a_burst_of_missed_ticks_is_a_slip(tmp_path):
    run = run_with(tmp_path, {}, [])
    d = {"vcan1": daemon_log(overruns_at=[(T0 + 2.0, 5)])}
    assert [h.source for h in platform_stalls(run, d)] == ["caccd vcan1 missed 5 ticks"]


@pytest.mark.parametrize(("text", "code", "excused"), [
    ("lost the radar for 55 ms", Code.RADAR_TIMEOUT, True),  # reworded: the code decides
    ("own sensor timeout", Code.OWN_SENSOR_LOST, False),  # says "timeout", is none
])
def test_the_verdict_reads_the_code_not_the_sentence(tmp_path, text, code, excused):
    run = run_with(tmp_path, {4.85: 0.033}, [LATE_HIL])
    sources = [s.source for s in platform_stalls(run, daemon(text, 4.95, code))]
    assert (f"caccd vcan1: {text} during a slip" in sources) is excused


def test_timeout_without_a_slip_stays_a_failure(tmp_path):
    run = run_with(tmp_path, {4.85: 0.033}, [LATE_HIL])
    assert platform_stalls(run, daemon("radar timeout (55 ms)", 8.0)) == []


def test_small_slips_do_not_excuse_anything(tmp_path):
    run = run_with(tmp_path, {}, ["event=stall t=4.850 ms=12.0 slots=1 gc_ms=0.0"])
    assert platform_stalls(run, daemon("radar timeout (55 ms)", 4.9)) == []


def test_the_monitor_reads_this_process_and_the_machine():
    mon = load.LoadMonitor(period=0.01)
    mon.watch("me", os.getpid())
    mon.start()
    end = time.monotonic() + 0.6
    while time.monotonic() < end:  # 0.6 s of CPU (the sampler waits for the GIL meanwhile)
        pass
    samples = mon.stop()
    assert len(samples) >= 5
    w = load.window(samples, samples[0].wall, samples[-1].wall)
    assert w is not None and w.bench > 0.3 and w.busy * load.CPUS >= w.bench * 0.8
    assert load.cpu_seconds(samples, samples[0].wall, samples[-1].wall)["me"] > 0.05


@pytest.mark.parametrize(("freezes", "busy_then", "cause"), [
    ([(T0 + 4.84, T0 + 4.88)], 1.0, load.FROZE),  # the probe stopped: frozen, however busy
    ([], 0.1, load.BENCH),  # the probe kept running: the bench's own slip, however idle
])
def test_the_freeze_probe_decides_where_it_ran(tmp_path, freezes, busy_then, cause):
    samples = machine(at=(4.5, 5.2), busy_then=busy_then, bench_then=0.2)
    run = run_with(tmp_path, {4.85: 0.033}, [LATE_HIL], samples)
    run.freezes = freezes
    slips = [h for h in hiccups(run, daemon("radar timeout (55 ms)", 4.95)) if h.severe]
    assert slips and {h.cause for h in slips} == {cause}


def test_the_freeze_probe_says_where_the_machine_stopped():
    probe = load.FreezeProbe()
    probe.fifo, probe.gaps = True, [(100.0, 100.05)]
    assert probe.froze(100.04, 100.2) and probe.froze(99.9, 100.01)
    assert not probe.froze(100.06, 101.0) and not probe.froze(99.0, 99.99)
    probe.fifo = False  # never ran under SCHED_FIFO: it proves nothing
    assert not probe.froze(100.04, 100.2)


# a daemon woke at T0 + 6.0 having missed one tick: it could not run from 5.98 on
@pytest.mark.parametrize(("freezes", "cause"), [
    ([(T0 + 5.985, T0 + 5.997)], load.FROZE),  # its CPU froze across the missed deadline
    ([(T0 + 5.80, T0 + 5.81)], load.BENCH),  # a freeze, but long before: no excuse
    ([(T0 + 6.01, T0 + 6.03)], load.BENCH),  # ... or after it woke
    ([], load.BENCH),  # the probes kept running: the bench's own slip
])
def test_a_missed_tick_is_excused_only_by_a_freeze_across_it(tmp_path, freezes, cause):
    run = run_with(tmp_path, {}, [], machine(bench=0.3))
    run.freezes = freezes
    assert missed_ticks(run, [OverrunAt(T0 + 6.0, 1)]) == [MissedTicks(6.0, 1, cause)]


def test_ticks_missed_outside_the_scenario_are_not_counted(tmp_path):
    run = run_with(tmp_path, {}, [], machine())
    run.freezes = []
    end = T0 + run.scenario.duration
    assert missed_ticks(run, [OverrunAt(T0 - 1.0, 3), OverrunAt(end + 1.0, 2)]) == []


def test_the_probe_sees_its_own_process_stopped():
    """SIGSTOP the probe's process for 50 ms: every CPU's probe reports the gap (what a
    frozen virtual CPU looks like to it)."""
    probe = load.FreezeProbe().start()
    time.sleep(0.2)
    assert probe._proc is not None
    a = time.time()
    os.kill(probe._proc.pid, signal.SIGSTOP)
    time.sleep(0.05)
    os.kill(probe._proc.pid, signal.SIGCONT)
    b = time.time()
    time.sleep(0.2)
    probe.stop()
    long = [(s, e) for s, e in probe.gaps if e - s >= 0.04]
    assert len(long) == len(os.sched_getaffinity(0))
    assert all(a - 0.01 <= s and e <= b + 0.01 for s, e in long)



def fallback(at: float, code: str = "FALLBACK_STALE") -> list[DbwEvent]:
    return [DbwEvent(1, at, "ENGAGED", "engaged"),
            DbwEvent(1, at, code, "fallback: setpoint stale (51 ms)")]


@pytest.mark.parametrize(("setpoint_gaps", "at", "excused"), [
    ({4.85: 0.028}, 4.9, True),  # the setpoints slipped (short of severe) and it fell back
    ({}, 4.9, True),  # the HIL's publication slipped beside it
    ({4.85: 0.028}, 8.0, False),  # no slip near it: a plain failure
])
def test_a_drive_by_wire_fallback_shares_the_cause_of_a_slip_beside_it(
        tmp_path, setpoint_gaps, at, excused):
    run = run_with(tmp_path, {}, [LATE_HIL] if not setpoint_gaps else [],
                   setpoint_gaps=setpoint_gaps)
    run.freezes = [(T0 + 4.84, T0 + 4.88)]
    stalls = platform_stalls(run, NO_DAEMON_EVENTS, fallback(at))
    sources = [s.source for s in stalls]
    assert ("drive-by-wire vcan1: fallback: setpoint stale (51 ms) during a slip"
            in sources) is excused
    assert all(s.cause == load.FROZE for s in stalls)


def test_a_fallback_the_bench_caused_is_an_overload(tmp_path):
    samples = machine(at=(4.7, 5.0), busy_then=1.0, bench_then=1.9)
    run = run_with(tmp_path, {}, [], samples, setpoint_gaps={4.85: 0.028})
    slips = [h for h in hiccups(run, NO_DAEMON_EVENTS, fallback(4.9)) if h.severe]
    assert [(h.source.split(":")[0], h.cause) for h in slips] == [
        ("drive-by-wire vcan1", load.BENCH)]


def test_a_fallback_a_setpoint_fault_caused_is_not_a_slip(tmp_path):
    """fault-setpoint-crc corrupts the setpoints on purpose: its fallback is the expected
    reaction, whatever slipped beside it."""
    late = "event=stall t=5.010 ms=23.0 slots=2 gc_ms=0.0"
    run = run_with(tmp_path, {}, [late], scenario=str(FAULTS / "setpoint-crc.yaml"))
    run.freezes = [(T0 + 5.0, T0 + 5.03)]
    slips = hiccups(run, NO_DAEMON_EVENTS, fallback(5.03, "FALLBACK_INVALID"))
    assert [s.source for s in slips] == ["HIL publication"]


@pytest.mark.parametrize(("code", "named"), [
    ("FALLBACK_STALE", True), ("FALLBACK_INVALID", True), ("DISENGAGED", False)])
def test_acceptance_names_every_fallback_by_its_code(code, named):
    report = SimpleNamespace(hil=SimpleNamespace(dbw_events=fallback(33.9, code)))
    problems = acceptance.drive_by_wire(report)
    assert (problems == [f"vehicle 1: drive-by-wire {code} at t = 33.900 s "
                         "(fallback: setpoint stale (51 ms))"]) is named
    assert named or problems == []
