"""The generated fast paths decode and pack bit for bit as the general path does, and step
aside (None) exactly where the general path refuses."""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cacc import compiled
from cacc.contract import FRAME_TYPES, Codec
from cacc.errors import FrameError

from .test_bitpack import MESSAGES

CODEC = Codec()
SPECS = list(CODEC._by_name.values())


def general_decode(spec, data):
    try:
        return CODEC._decode_checked(spec, data)
    except FrameError:
        return None


def general_pack(spec, value):
    try:
        return CODEC._pack(spec, spec.name, value)
    except FrameError:
        return None


def test_every_shipped_message_has_both_fast_paths():
    assert {s.name for s in SPECS if s.fast_decode and s.fast_pack and s.fast_check} \
        == {s.name for s in SPECS}


@settings(max_examples=300, deadline=None)
@given(spec=st.sampled_from(SPECS), data=st.binary(min_size=0, max_size=9),
       counter=st.integers(0, 15), protect=st.booleans())
def test_decode_is_the_general_path(spec, data, counter, protect):
    """Random payloads, most of them with a valid CRC (a random one almost never is), some
    with counter 15, the wrong length or values out of range."""
    if protect and len(data) >= 2:
        raw = bytearray(data)
        raw[1] = (raw[1] & 0xF0) | counter
        data = CODEC.protect(spec.name, bytes(raw))
    fast = spec.fast_decode(data)
    assert fast == general_decode(spec, data)
    assert fast is None or type(fast.value) is spec.kind
    checked = spec.fast_check(data)  # the same checks, no value: refuses exactly as decode
    assert (checked is None) == (fast is None)
    assert fast is None or checked == (compiled.NO_COUNTER if fast.counter is None
                                       else fast.counter)


def _values(kind):
    """Field values of ``kind``: finite, far out of range, or not finite at all."""
    number = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                       st.floats(-1e3, 1e3), st.integers(-300, 300))
    return st.tuples(*[number] * len(dataclasses.fields(kind))).map(lambda v: kind(*v))


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.name)
@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_pack_is_the_general_path(spec, data):
    value = data.draw(_values(spec.kind))
    fast = spec.fast_pack(value)
    assert fast == general_pack(spec, value)
    finite = all(math.isfinite(float(v)) for v in spec.values_of(value))
    assert (fast is None) == (not finite)


@pytest.mark.parametrize("message, names, layout", MESSAGES, ids=lambda x: getattr(x, "name", ""))
@settings(max_examples=100, deadline=None)
@given(data=st.data())
def test_every_scaling_decodes_and_packs_as_the_layout(message, names, layout, data):
    """The synthetic DBC's odd starts, signed and named signals and short frames too."""
    inf = math.inf
    decoding = [(n, n, False, False, -inf, inf) for n in names]
    decode = compiled.decoder(message.name, layout, decoding, None, 15, lambda *v: v,
                              lambda _name, value, counter: (value, counter))
    payload = data.draw(st.binary(min_size=layout.length, max_size=layout.length))
    assert decode(payload) == (tuple(float(v) for v in layout.unpack(payload)), None)
    sigs = {s.name: s for s in message.signals}
    values = tuple(data.draw(st.floats(sigs[n].minimum, sigs[n].maximum)) for n in names)
    encoding = [(n, n, float(sigs[n].minimum), float(sigs[n].maximum)) for n in names]
    pack = compiled.packer(layout, encoding, lambda v: v)
    assert pack(values) == layout.pack(values)


def test_a_frame_type_names_only_messages_the_codec_compiled():
    assert {n for k in FRAME_TYPES for n in k.MESSAGES} == {s.name for s in SPECS}
