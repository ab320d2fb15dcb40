"""The relay's read-only tap (``cacc_hil.bus.tap``), on a real relay process and both of its
transports: it gets every data frame of its channel in the relay's order with the time the
relay stamped, takes a burst in one read however the kernel split it, skips remote frames,
and says in one error when the relay has gone."""

from __future__ import annotations

import time

import can
import pytest

from cacc_hil.bus.tap import Tap
from tests.conftest import start_relay

pytestmark = pytest.mark.processes


@pytest.fixture(params=["unix", "tcp"])
def relay(request, tmp_path):  # type: ignore[no-untyped-def]
    yield from start_relay(tmp_path, tcp=request.param == "tcp")


def wait_for(tap: Tap, n: int) -> list:
    got: list = []
    deadline = time.monotonic() + 5.0
    while len(got) < n and time.monotonic() < deadline:
        got += tap.frames()
        time.sleep(0.01)
    return got


def test_a_tap_gets_the_channel_in_order_with_the_relays_time(relay):
    _, address = relay
    sender = can.Bus(interface="cacc-relay", channel=f"{address}/test")
    tap, other = Tap(f"{address}/test", "vehicle1"), Tap(f"{address}/other")
    try:
        assert tap.frames() == []  # nothing yet: it does not block
        n = 1000  # unread until the end: within what the relay keeps for a reader
        for i in range(n):
            sender.send(can.Message(arbitration_id=0x100 + i % 7, data=i.to_bytes(4, "little"),
                                    is_extended_id=False), timeout=1.0)
        sender.send(can.Message(arbitration_id=0x123, is_remote_frame=True, dlc=2,
                                is_extended_id=False))
        got = wait_for(tap, n)
        assert [(c, fid, data) for c, _t, fid, data in got] == [
            ("vehicle1", 0x100 + i % 7, i.to_bytes(4, "little")) for i in range(n)]
        stamps = [t for _c, t, _f, _d in got]
        assert stamps == sorted(stamps) and abs(stamps[-1] - time.time()) < 5
        assert other.frames() == []  # another channel's tap: nothing of this one
    finally:
        sender.shutdown()
        other.close()
    tap.close()


def test_a_relay_that_went_away_is_one_error(relay):
    proc, address = relay
    tap = Tap(f"{address}/test")
    proc.terminate()
    proc.wait(10)
    with pytest.raises(can.CanOperationError, match="the relay closed the connection"):
        wait_for(tap, 1)
        tap.frames()
    tap.close()
