"""The bench's relay and its python-can interface, as real processes, on both of its
transports (its abstract Unix socket, and 127.0.0.1 with ``--tcp``).

A frame reaches every other client of its channel and no one else, filters work as on any
python-can bus, a reader that stops reading loses its own frames without delaying anyone,
everything carried is recorded as candump -L, and bad channels give one clear line.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import can
import pytest

from cacc_hil import cli_bench
from cacc_hil.bus import buses, wire
from cacc_hil.bus.relay import QUEUE_LIMIT
from cacc_hil.bus.relaybus import parse_channel
from tests.conftest import start_relay

pytestmark = pytest.mark.processes


@pytest.fixture(params=["unix", "tcp"])
def relay(request, tmp_path):  # type: ignore[no-untyped-def]
    """This module's relay: every test runs on each transport."""
    yield from start_relay(tmp_path, tcp=request.param == "tcp")


def bus(address: str, name: str = "test", **kw) -> can.BusABC:  # type: ignore[no-untyped-def]
    return can.Bus(interface="cacc-relay", channel=f"{address}/{name}", **kw)


def msg(i: int, data: bytes = b"\x01\x02") -> can.Message:
    return can.Message(arbitration_id=i, data=data, is_extended_id=False)


def test_a_frame_reaches_the_others_of_its_channel_only(relay):
    _, address = relay
    a, b, c, other = bus(address), bus(address), bus(address), bus(address, "other")
    try:
        a.send(msg(0x100, b"\xaa" * 8))
        for reader in (b, c):
            got = reader.recv(1.0)
            assert got is not None and got.arbitration_id == 0x100
            assert bytes(got.data) == b"\xaa" * 8 and got.channel == "test"
            assert abs(got.timestamp - time.time()) < 5  # stamped by the relay, wall clock
        assert a.recv(0.1) is None  # not echoed to its sender
        assert other.recv(0.1) is None  # nor to another channel
    finally:
        for x in (a, b, c, other):
            x.shutdown()


def test_filters_and_frame_kinds(relay):
    _, address = relay
    a = bus(address)
    b = bus(address, can_filters=[{"can_id": 0x100, "can_mask": 0x7FF, "extended": False}])
    try:
        a.send(msg(0x101))
        a.send(can.Message(arbitration_id=0x100, data=b"\x05", is_extended_id=False))
        a.send(can.Message(arbitration_id=0x18DAF110, data=b"\x01", is_extended_id=True))
        got = b.recv(1.0)
        assert got is not None and got.arbitration_id == 0x100 and bytes(got.data) == b"\x05"
        assert b.recv(0.1) is None
        with pytest.raises(can.CanOperationError, match="classic CAN"):
            a.send(can.Message(arbitration_id=1, data=bytes(12), is_fd=True))
    finally:
        a.shutdown()
        b.shutdown()


def test_a_reader_that_stops_reading_delays_nobody(relay):
    """A paused daemon or recorder: its queue fills, its frames drop, the others' keep
    flowing at once."""
    _, address = relay
    sender, stuck, live = bus(address), bus(address), bus(address)
    try:
        n = 3 * QUEUE_LIMIT // wire.SIZE + 20_000  # beyond the queue and the kernel buffers
        worst = 0.0
        for i in range(n):
            sender.send(msg(0x200 + i % 16), timeout=1.0)
            t0 = time.monotonic()
            got = live.recv(1.0)
            worst = max(worst, time.monotonic() - t0)
            assert got is not None, i
        assert worst < 0.5
        kept = 0
        while stuck.recv(0.2) is not None:
            kept += 1
        assert 0 < kept < n  # it got what fitted, and lost the rest
    finally:
        for x in (sender, stuck, live):
            x.shutdown()


def test_everything_carried_is_recorded_as_candump(relay, tmp_path):
    proc, address = relay
    a, b = bus(address), bus(address)
    try:
        for i in range(50):
            (a if i % 2 else b).send(msg(0x300 + i, bytes([i])))
        time.sleep(0.2)
    finally:
        a.shutdown()
        b.shutdown()
    proc.send_signal(signal.SIGTERM)
    out, _ = proc.communicate(timeout=5)
    assert "event=relay_summary channel=test frames=50" in out
    frames = list(can.LogReader(str(tmp_path / "rec" / "test.log")))
    got = sorted((f.arbitration_id, bytes(f.data)) for f in frames)
    assert got == [(0x300 + i, bytes([i])) for i in range(50)]
    odd = [f.arbitration_id for f in frames if f.arbitration_id % 2]
    assert odd == sorted(odd)  # one sender's frames in the order it sent them
    assert (tmp_path / "rec" / "other.log").read_text() == ""


def test_unknown_channel_and_unreachable_relay_are_one_clear_line(relay):
    _, address = relay
    with pytest.raises(can.CanInitializationError, match=r"refused nope.*have test, other"):
        bus(address, "nope")
    for gone in ("127.0.0.1:1/test", "@cacc-relay-0-0/test"):
        with pytest.raises(can.CanInitializationError,
                           match=f"cannot reach the bench relay at {gone.split('/')[0]} "):
            can.Bus(interface="cacc-relay", channel=gone)
    for bad in ("vcan1", "@/vcan1", "@name", "127.0.0.1:x/vcan1", "127.0.0.1:1/"):
        with pytest.raises(can.CanInitializationError,
                           match="is not @NAME/CHANNEL or HOST:PORT/CHANNEL"):
            can.Bus(interface="cacc-relay", channel=bad)


@pytest.mark.parametrize(("channel", "address", "name"), [
    ("@cacc-relay-4242-1/vcan1", "\0cacc-relay-4242-1", "vcan1"),
    ("127.0.0.1:40123/vcan2", ("127.0.0.1", 40123), "vcan2"),
])
def test_channel_names_the_relay_and_the_channel(channel, address, name):
    assert parse_channel(channel) == (address, name)


def test_the_bench_offers_every_bus():
    ap = __import__("argparse").ArgumentParser()
    cli_bench.add_subparser(ap.add_subparsers())
    bench = ap._subparsers._group_actions[0].choices["bench"]  # type: ignore[union-attr]
    bus_choices = next(a.choices for a in bench._actions if a.dest == "bus")
    assert tuple(bus_choices) == buses.BUSES


def test_caccd_names_a_bad_relay_channel_in_one_line():
    done = subprocess.run([sys.executable, "-m", "caccd.app", "--config", "config/vehicle1.yaml",
                           "--interface", "cacc-relay", "--channel", "127.0.0.1:1/vcan1"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode != 0
    lines = [x for x in done.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and "cannot reach the bench relay" in lines[0], done.stderr


def test_a_client_joining_a_busy_channel_gets_its_answer_then_the_frames(relay):
    """Frames may follow the relay's OK in the same segment; the client must not read them
    as part of the answer."""
    _, address = relay
    sender = bus(address)
    try:
        for _ in range(20):
            for i in range(50):
                sender.send(msg(0x400 + i))
            late = bus(address)  # joins while frames flow
            sender.send(msg(0x123))
            got = late.recv(1.0)
            assert got is not None and got.arbitration_id in {0x123, *range(0x400, 0x432)}
            late.shutdown()
    finally:
        sender.shutdown()
