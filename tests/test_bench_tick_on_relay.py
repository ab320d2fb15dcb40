"""The benchmarks' daemon tick (``bench/tick.py``'s ``_daemon_tick``) on the bench relay: a
real relay process is started for it, the daemon engages and every frame it sends goes to
that relay's socket, none fails; on leaving, and when the set-up fails, the relay is
stopped."""

from __future__ import annotations

import pytest

from cacc.modes import Mode

from .benchtools import tool


@pytest.mark.parametrize("bus_kind", ["virtual", "relay"])
def test_the_tick_engages_and_sends_every_frame(bus_kind):
    with tool("tick")._daemon_tick(bus_kind) as (step, split):
        svc = split.service
        for k in range(60):
            step(k)
        assert svc.state.mode is Mode.CACC
        assert svc.send_failures == 0
        assert svc.sent >= 3 * 50  # setpoint, V2V and status each tick once engaged
        info = svc.bus.channel_info
    assert info.startswith("cacc-relay") == (bus_kind == "relay")


@pytest.fixture
def started(monkeypatch):
    """Every relay ``_daemon_tick`` brings up, as ``cacc_hil.bus.buses.bring_up`` returned it."""
    import cacc_hil.bus.buses as buses

    relays = []
    real = buses.bring_up

    def recording(*args, **kwargs):
        relays.append(real(*args, **kwargs))
        return relays[-1]

    monkeypatch.setattr(buses, "bring_up", recording)
    return relays


def test_leaving_stops_the_relay(started):
    with tool("tick")._daemon_tick("relay") as (step, _):
        step(0)
        assert started[0].servers[0].poll() is None
    assert started[0].servers[0].poll() is not None


def test_a_failed_set_up_stops_the_relay(monkeypatch, started):
    import can

    def refusing(*args, **kwargs):
        raise can.CanInitializationError("refused for the test")

    monkeypatch.setattr(can, "Bus", refusing)
    with pytest.raises(can.CanInitializationError), tool("tick")._daemon_tick("relay"):
        pass
    assert started[0].servers[0].poll() is not None
