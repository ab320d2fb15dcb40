"""caccd's real loop (timerfd + can.Notifier) on python-can's virtual bus, scripted inputs."""

from __future__ import annotations

import asyncio
import itertools
import uuid

import can
import pytest

from cacc.config import load_config
from cacc.contract import Codec
from cacc.control import build_controller
from cacc.modes import Mode
from cacc_hil.script import SensorScript
from caccd.service import Service

from .conftest import CONFIG

CYCLES = 120  # 1.2 s of inputs


@pytest.fixture(scope="module")
def run():
    cfg = load_config(CONFIG / "vehicle1.yaml")
    channel = f"loop-{uuid.uuid4().hex}"
    codec = Codec()
    bus = can.Bus(interface="virtual", channel=channel)
    sender = can.Bus(interface="virtual", channel=channel)
    tap = can.Bus(interface="virtual", channel=channel)
    svc = Service(cfg, build_controller(cfg), bus, codec)
    script = SensorScript(cfg, codec, spacing=21.0)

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
    return cfg, svc, frames


def of(frames, name):
    return [f for f in frames if f.name == name]


def test_modes_go_off_standby_cacc(run):
    _cfg, _svc, frames = run
    modes = [f.value.mode for f in of(frames, "ACC_SETPOINT")]
    seen = [m for i, m in enumerate(modes) if i == 0 or modes[i - 1] != m]
    assert seen[:3] == [Mode.OFF, Mode.STANDBY, Mode.CACC]


def test_one_setpoint_v2v_and_status_per_tick(run):
    _cfg, svc, frames = run
    sp, v2v, st = of(frames, "ACC_SETPOINT"), of(frames, "V2V_OUT"), of(frames, "CACC_STATUS")
    # plus the two shutdown frames (setpoint, status); V2V_OUT from the first tick that had
    # the vehicle's own speed and acceleration, then every tick
    assert len(sp) == len(st) == svc.stats.ticks + 1
    # (a tick whose own sensors had timed out sends none: its SeqNr is skipped)
    assert svc.stats.ticks - 10 <= len(v2v) <= svc.stats.ticks
    assert svc.stats.ticks >= CYCLES


def test_counters_crc_and_sequence(run):
    _cfg, _svc, frames = run
    sp = of(frames, "ACC_SETPOINT")  # decode already checked every CRC
    assert [f.counter for f in sp] == [i % 15 for i in range(len(sp))]
    # the tick number: it skips only where ticks were missed (or had no own speed)
    seqs = [f.value.seq_nr for f in of(frames, "V2V_OUT")]
    skipped = sum((b - a) % 256 - 1 for a, b in itertools.pairwise(seqs))
    assert all(1 <= (b - a) % 256 <= 5 for a, b in itertools.pairwise(seqs))
    assert skipped <= _svc.stats.overruns + 5


def test_setpoints_follow_the_law_within_the_envelope(run):
    cfg, _svc, frames = run
    engaged = [f.value.accel_cmd for f in of(frames, "ACC_SETPOINT") if f.value.engaged]
    assert engaged, "never engaged"
    lim = cfg.limits
    assert all(lim.accel_min <= u <= lim.accel_max for u in engaged)
    steps = [abs(b - a) for a, b in itertools.pairwise(engaged)]
    assert max(steps) <= lim.jerk_max * cfg.ts + 0.0011  # one DBC step of rounding
    assert engaged[-1] > 0.01  # 1 m too far back: it closes the gap


def test_status_and_tick_stats_report_timing(run):
    _cfg, svc, frames = run
    st = of(frames, "CACC_STATUS")
    assert [f.value.mode for f in st][-1] == Mode.OFF
    assert of(frames, "CACC_TICK_STATS"), "no tick statistics frame"
    assert svc.stats.summary().lateness_p50 >= 0.0


def test_final_setpoint_is_disengaged(run):
    _cfg, _svc, frames = run
    last = of(frames, "ACC_SETPOINT")[-1].value
    assert not last.engaged and last.accel_cmd == 0.0 and last.mode == Mode.OFF
