"""How the relay's addresses are written and bound (``cacc_hil.bus.wire``): ``@NAME`` where a
person or a channel string sees it, ``\\0NAME`` where the kernel takes it."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from cacc_hil.bus import wire


@given(st.text(alphabet=st.characters(blacklist_characters="\0@"), min_size=1))
def test_written_and_bound_are_each_others_inverse(name):
    assert wire.bound("@" + name) == "\0" + name
    assert wire.written(wire.bound("@" + name)) == "@" + name


@pytest.mark.parametrize(("address", "tcp", "ok"), [
    ("@cacc-relay-4242-1", False, True),
    ("127.0.0.1:40123", True, True),
    ("127.0.0.1:40123", False, False),  # asked for the Unix socket, got TCP
    ("@cacc-relay-4242-1", True, False),
    ("", False, False),  # the relay died before it printed anything
    ("Traceback (most recent call last):", False, False),
    ("0.0.0.0:40123", True, False),  # never anything but loopback
    ("@other-4242-1", False, False),
])
def test_a_started_relay_is_known_by_what_it_prints(address, tcp, ok):
    assert wire.is_relay_address(address, tcp) is ok
