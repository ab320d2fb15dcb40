"""A counter or checksum field read and written in place agrees with cantools, bit for bit,
for Intel and Motorola signals anywhere in the payload."""

from __future__ import annotations

from cantools.database.can import Message, Signal
from hypothesis import given
from hypothesis import strategies as st

from cacc.bitfield import BitField


@st.composite
def placed(draw: st.DrawFn) -> tuple[Message, Signal, int, bytes]:
    length = draw(st.integers(1, 8))
    width = draw(st.integers(1, min(16, length * 8)))
    order = draw(st.sampled_from(["little_endian", "big_endian"]))
    if order == "little_endian":
        start = draw(st.integers(0, length * 8 - width))
    else:  # Motorola: the MSB's bit, in the DBC's sawtooth numbering
        msb = draw(st.integers(0, length * 8 - width))  # from the payload's first bit
        start = (msb // 8) * 8 + 7 - msb % 8
    sig = Signal("F", start, width, byte_order=order)
    message = Message(0x123, "M", length, [sig], strict=True)
    value = draw(st.integers(0, (1 << width) - 1))
    payload = draw(st.binary(min_size=length, max_size=length))
    return message, sig, value, payload


@given(placed())
def test_a_field_reads_what_cantools_wrote(case: tuple[Message, Signal, int, bytes]) -> None:
    message, sig, value, _payload = case
    data = message.encode({"F": value}, scaling=False)
    assert BitField.of(sig, message.length).get(data) == value


@given(placed())
def test_a_field_writes_what_cantools_reads_and_leaves_the_rest(
        case: tuple[Message, Signal, int, bytes]) -> None:
    message, sig, value, payload = case
    field = BitField.of(sig, message.length)
    data = bytearray(payload)
    field.put(data, value)
    assert message.decode(bytes(data), scaling=False)["F"] == value
    # every other bit is the payload's own: the field's put, cleared, is the payload cleared
    assert field.cleared(data) == field.cleared(payload)
