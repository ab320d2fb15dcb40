"""A daemon on several channels whose one channel fails on receive stops reading that one
alone (``channel_lost``, the inputs it carries then time out into their own faults) and
ticks on with the others; the default profile's one channel still stops the daemon."""

from __future__ import annotations

import asyncio
import dataclasses
import logging
import socket

import can
import pytest

from cacc.config import ChannelBinding, load_config
from cacc.control import build_controller
from cacc.profile_load import vehicle_profile
from cacc_hil.bus.buses import bring_up
from caccd.service import Service

from .conftest import CONFIG

pytestmark = pytest.mark.processes  # the bench's relay, as caccd meets it in cacc bench

TICKS = 60


def test_a_failed_channel_stops_alone_and_the_daemon_ticks_on(
        caplog: pytest.LogCaptureFixture) -> None:
    chans = bring_up(["lost-vehicle", "lost-radar", "lost-v2v"], prefer="relay")
    buses: dict[str, can.BusABC] = {}
    try:
        base = load_config(CONFIG / "sedan" / "vehicle1.yaml")
        cfg = dataclasses.replace(base, channels={
            n: ChannelBinding(chans.interface, ch)
            for n, ch in zip(("vehicle", "radar", "v2v"), chans.channels, strict=True)})
        profile, bound = vehicle_profile(cfg)
        buses = {n: can.Bus(interface=b.interface, channel=b.channel) for n, b in bound.items()}
        svc = Service(cfg, build_controller(cfg), buses["vehicle"], profile=profile,
                      buses=buses)

        async def run() -> int:
            task = asyncio.create_task(svc.run(max_ticks=TICKS))
            await asyncio.sleep(0.2)
            lost_at = svc.k
            # the radar channel's connection ends, as when its relay or interface goes
            buses["radar"]._sock.shutdown(socket.SHUT_RD)  # type: ignore[attr-defined]
            await task
            return lost_at

        with caplog.at_level(logging.ERROR):
            lost_at = asyncio.run(run())
    finally:
        for b in buses.values():
            b.shutdown()
        chans.close()
    assert svc.lost_channels == ["radar"]
    assert svc.failure is None  # not stopped: the others still read
    assert svc.k + 1 >= TICKS > lost_at + 10
    lost = [r for r in caplog.records if r.getMessage() == "channel_lost"]
    assert [r.fields["channel"] for r in lost] == ["radar"]  # type: ignore[attr-defined]
    assert not [r for r in caplog.records if r.getMessage() == "receive_failed"]
