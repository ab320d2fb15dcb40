"""The generated decoders and packers of the car's messages compute what the general path
computes, bit for bit, over random payloads and values; where the general path refuses a
payload the generated one returns None."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from cacc.errors import FrameError
from cacc.modes import Mode
from cacc.profile_load import load_profile
from cacc.vehicle_codec import VehicleCodec

CODEC = VehicleCodec(load_profile("sedan"), 0.3)
FEEDS = [feed for feeds in CODEC.feeds.values() for feed in feeds.values()]


@pytest.mark.parametrize("feed", FEEDS, ids=lambda f: f.codec.name)
@given(payload=st.binary(min_size=0, max_size=9))
def test_a_generated_decoder_is_the_general_path(feed, payload: bytes) -> None:  # type: ignore[no-untyped-def]
    try:
        raw, counter = feed.codec.decode(payload, feed.names)
    except FrameError:
        assert feed.fast(payload) is None
        return
    want = tuple(f.to_si(v) for f, v in zip(feed.fields, raw, strict=True))
    assert feed.fast(payload) == (counter, want)


@pytest.mark.parametrize("feed", FEEDS, ids=lambda f: f.codec.name)
@given(data=st.data())
def test_a_good_frame_takes_the_generated_path(feed, data: st.DataObject) -> None:  # type: ignore[no-untyped-def]
    signals = {}
    for f in feed.fields:
        sig = f.ref.signal
        signals[sig.name] = data.draw(st.floats(float(sig.minimum), float(sig.maximum)))
    payload = feed.codec.encode(signals, data.draw(st.integers(0, 100)))
    assert feed.fast(payload) is not None


@given(command=st.floats(-30.0, 30.0), engaged=st.booleans(), takeover=st.booleans(),
       counter=st.integers(0, 100))
def test_the_generated_request_packer_is_the_general_encode(command: float, engaged: bool,
                                                           takeover: bool, counter: int) -> None:
    sp = CODEC.setpoint
    assert sp is not None
    _ch, _fid, fast = CODEC.encode_setpoint(Mode.CACC, engaged, takeover, command, counter)
    values = {sp.accel.signal.name: command}
    words = {"engaged": float(engaged), "takeover": float(takeover)}
    for sig, what in sp.bits:
        values[sig.name] = words[what] if isinstance(what, str) else float(what)
    codec = CODEC.codecs[(sp.accel.channel, sp.accel.message.name)]
    assert fast == codec.encode(values, counter)
