"""caccd's real loop (timerfd + can.Notifier) on python-can's virtual bus, scripted inputs."""

from __future__ import annotations

import asyncio
import copy
import itertools
import time
import uuid
from dataclasses import dataclass

import can
import pytest

from cacc.config import load_config
from cacc.contract import Codec
from cacc.control import Law, StepInputs, build_controller, control_step
from cacc.modes import Mode
from cacc_hil.platform.load import FreezeProbe
from cacc_hil.platform.retry import until_valid
from cacc_hil.world.script import SensorScript
from caccd.service import Service
from caccd.stats import Summary
from caccd.step import DaemonState, Sample, TickOutput

from .conftest import CONFIG

CYCLES = 120  # 1.2 s of inputs
# a wake-up that missed this many ticks was a stall of 40+ ms, at the inputs' 50 ms
# timeouts. It is run again only when the freeze probe saw a CPU stop inside it (the
# machines here freeze a virtual CPU for 35-130 ms now and then): the loop's own stall
# fails the tests
STALL_TICKS = 4
ATTEMPTS = 3


@pytest.fixture(scope="module")
def run():
    def attempt(_k: int):  # type: ignore[no-untyped-def]
        probe = FreezeProbe().start()
        try:
            result, stalls = one_run()
        finally:
            probe.stop()
        froze = bool(stalls) and all(probe.froze(a, b) for a, b in stalls)
        return result, stalls, froze

    (result, _stalls, _froze), discarded = until_valid(attempt, lambda r: not r[2], ATTEMPTS)
    if discarded:
        print(f"discarded {len(discarded)} run(s) stalled while the machine froze: "
              f"{[stalls for _, stalls, _ in discarded]}")
    return result


def one_run():  # type: ignore[no-untyped-def]
    """The loop for CYCLES cycles: (config, service, frames, ticks), and the wall-time
    windows (start, end) of each wake-up that missed STALL_TICKS or more ticks."""
    cfg = load_config(CONFIG / "vehicle1.yaml")
    channel = f"loop-{uuid.uuid4().hex}"
    codec = Codec()
    bus = can.Bus(interface="virtual", channel=channel)
    sender = can.Bus(interface="virtual", channel=channel)
    tap = can.Bus(interface="virtual", channel=channel)
    svc = Service(cfg, build_controller(cfg), bus, codec)
    script = SensorScript(cfg, codec, spacing=21.0)
    ticks: list[Tick] = []
    tick = svc.tick

    stalls: list[tuple[float, float]] = []

    def recorded(missed: int):
        """The real tick, with what it sampled and the controller state it started from."""
        if missed >= STALL_TICKS:
            now = time.time()  # the probe's clock
            stalls.append((now - (missed + 1) * cfg.ts, now))
        before, published = copy.deepcopy(svc.state), svc.summary
        sampled = []
        sample = svc.sample
        svc.sample = lambda m: sampled.append(sample(m)) or sampled[-1]  # type: ignore[method-assign]
        try:
            out = tick(missed)
        finally:
            svc.sample = sample  # type: ignore[method-assign]
        ticks.append(Tick(svc.k, before, sampled[0], out, published))
        return out

    svc.tick = recorded  # type: ignore[method-assign]

    async def feed() -> None:
        await asyncio.sleep(0.05)
        for i in range(CYCLES):
            script.engage = i >= 30
            for m in script.cycle():
                sender.send(m)
            await asyncio.sleep(cfg.ts)
        svc.stop("test done")

    async def main() -> None:
        await asyncio.gather(svc.run(), feed())

    asyncio.run(main())
    frames = []
    while (m := tap.recv(0)) is not None:
        name = codec.name_of(m.arbitration_id)
        if name in ("ACC_SETPOINT", "V2V_OUT", "CACC_STATUS", "CACC_TICK_STATS"):
            frames.append(codec.decode(m.arbitration_id, m.data))
    for b in (bus, sender, tap):
        b.shutdown()
    return (cfg, svc, frames, ticks), stalls


@dataclass
class Tick:
    k: int
    before: DaemonState
    sample: Sample
    out: TickOutput
    summary: Summary  # the statistics its frames published


def of(frames, name):
    return [f for f in frames if f.name == name]


def test_modes_go_off_standby_cacc(run):
    _cfg, _svc, frames, _ticks = run
    modes = [f.value.mode for f in of(frames, "ACC_SETPOINT")]
    seen = [m for i, m in enumerate(modes) if i == 0 or modes[i - 1] != m]
    assert seen[:3] == [Mode.OFF, Mode.STANDBY, Mode.CACC]


def test_one_setpoint_v2v_and_status_per_tick(run):
    _cfg, svc, frames, _ticks = run
    sp, v2v, st = of(frames, "ACC_SETPOINT"), of(frames, "V2V_OUT"), of(frames, "CACC_STATUS")
    # plus the two shutdown frames (setpoint, status); V2V_OUT from the first tick that had
    # the vehicle's own speed and acceleration, then every tick
    assert len(sp) == len(st) == svc.stats.ticks + 1
    # (a tick whose own sensors had timed out sends none: its SeqNr is skipped)
    assert svc.stats.ticks - 10 <= len(v2v) <= svc.stats.ticks
    assert svc.stats.ticks >= CYCLES


def test_counters_crc_and_sequence(run):
    _cfg, _svc, frames, _ticks = run
    sp = of(frames, "ACC_SETPOINT")  # decode already checked every CRC
    assert [f.counter for f in sp] == [i % 15 for i in range(len(sp))]
    # the tick number: it skips only where ticks were missed (or had no own speed)
    seqs = [f.value.seq_nr for f in of(frames, "V2V_OUT")]
    skipped = sum((b - a) % 256 - 1 for a, b in itertools.pairwise(seqs))
    assert all(1 <= (b - a) % 256 <= 5 for a, b in itertools.pairwise(seqs))
    assert skipped <= _svc.stats.overruns + 5


def test_setpoints_are_control_steps_output_for_what_the_tick_sampled(run):
    """Every CACC tick's command is exactly what ``control_step`` gives for the sample the
    loop took and the state it started from; the frame carries it at the DBC's resolution."""
    cfg, _svc, frames, ticks = run
    ctrl = build_controller(cfg)
    cacc = [t for t in ticks if t.before.mode is Mode.CACC and t.out.mode is Mode.CACC
            and not t.before.blending and t.sample.missed == 0]
    assert len(cacc) >= CYCLES // 2, "too few CACC ticks to judge"
    for t in cacc:
        s = t.sample
        speed = s.wheel.rear_axle_speed * cfg.wheel_radius
        x = StepInputs(spacing=s.radar.spacing, speed=speed, pred_speed=s.v2v.speed,
                       accel=s.imu.long_accel, pred_accel=s.v2v.accel, pred_index=s.v2v_index,
                       law=Law.PREDICTOR)
        _, expected = control_step(ctrl, copy.deepcopy(t.before.ctrl), x)
        assert t.out.command == expected
    sent = [f.value.accel_cmd for f in of(frames, "ACC_SETPOINT") if f.value.engaged]
    commands = [t.out.command for t in ticks if t.out.engaged]
    assert sent == pytest.approx(commands, abs=0.0005)  # AccelCmd: 0.001 m/s^2 steps
    assert commands[-1] > 0.01  # 1 m too far back: it closes the gap


def test_status_and_tick_stats_report_the_loops_own_timing(run):
    """Each status frame carries its tick's published p99 lateness and each tick-stats
    frame the p50, p99 and max, at the DBC's resolution; after the first refresh they are
    real figures (a timerfd never fires early: every lateness is positive)."""
    _cfg, svc, frames, ticks = run
    st = of(frames, "CACC_STATUS")
    assert [f.value.mode for f in st][-1] == Mode.OFF
    for f, t in zip(st, ticks, strict=False):
        assert f.value.wake_lateness_p99 == pytest.approx(
            min(t.summary.lateness_p99 * 1000, 2.55), abs=0.005)
    with_stats = [t for t in ticks if t.k % svc._stats_ticks == 0]
    stats = [f.value for f in of(frames, "CACC_TICK_STATS")]
    assert len(stats) == len(with_stats) >= 2
    for f, t in zip(stats, with_stats, strict=True):
        s = t.summary
        assert (f.wake_lateness_p50, f.wake_lateness_p99, f.wake_lateness_max) == \
            pytest.approx((s.lateness_p50 * 1000, s.lateness_p99 * 1000,
                           s.lateness_max * 1000), abs=0.0005)
    refreshed = with_stats[-1].summary
    assert 0.0 < refreshed.lateness_p50 <= refreshed.lateness_p99 <= refreshed.lateness_max


def test_final_setpoint_is_disengaged(run):
    _cfg, _svc, frames, _ticks = run
    last = of(frames, "ACC_SETPOINT")[-1].value
    assert not last.engaged and last.accel_cmd == 0.0 and last.mode == Mode.OFF
