"""A bus server's lines after its address reach the bench whatever the timing
(``cacc_hil.bus.buses.first_line`` and ``Channels.close``): the relay prints its address, then its
``realtime`` lock_memory line a few milliseconds later, and a bench slowed by a busy machine
may read the address only once both wait in the pipe. Both must still be found: the
address at start, the realtime and summary lines at close."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from cacc_hil.bus.buses import Channels, first_line
from caccd.events import Realtime

# as the relay does (cacc_hil.bus.relay.main), the handler is in place before the address:
# a bench that stops it at once, as the read-at-once case does, must find its summary line.
# SIGTERM waits until both lines are out: a stop that came between them would leave the
# realtime line unsaid (on a busy machine the bench's close can come that soon), and what
# is tested here is the bench's reading, not when the server is stopped
SERVER = """
import signal, sys, time
def done(*_):
    print("event=relay_summary channel=vcan1 frames=0 dropped=0", flush=True)
    sys.exit(0)
signal.signal(signal.SIGTERM, done)
signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})
print("@cacc-relay-1-1", flush=True)
print("event=realtime setting=lock_memory result=granted", flush=True)
signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGTERM})
time.sleep(60)
"""


@pytest.mark.parametrize("wait_s", [0.0, 0.5], ids=["read-at-once", "both-lines-waiting"])
def test_the_lines_after_the_address_are_kept(wait_s):
    p = subprocess.Popen([sys.executable, "-c", SERVER], stdout=subprocess.PIPE, text=True)
    chans = Channels(["vcan1"], "cacc-relay", ["@cacc-relay-1-1/vcan1"], [p])
    try:
        time.sleep(wait_s)  # the bench, descheduled while the server printed both lines
        assert first_line(p) == "@cacc-relay-1-1"
    finally:
        codes = chans.close()
    assert codes == [0]
    assert chans.realtime == [Realtime("lock_memory", "granted")]
    assert chans.dropped == {"vcan1": 0}


def test_a_server_that_says_nothing_gives_an_empty_line():
    p = subprocess.Popen([sys.executable, "-c", "pass"], stdout=subprocess.PIPE, text=True)
    try:
        assert first_line(p) == ""
    finally:
        p.wait(10)
        assert p.stdout is not None
        p.stdout.close()
