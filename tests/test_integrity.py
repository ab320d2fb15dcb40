"""Every integrity scheme protects a payload that its own check accepts, rejects a payload
with one bit changed, carries its counter, and says in one line why it does not fit a
message whose layout it cannot use."""

from __future__ import annotations

import pytest
from cantools.database.can import Message, Signal
from hypothesis import given
from hypothesis import strategies as st

from cacc.contract import AccelSetpoint, Codec, load_database
from cacc.integrity import IntegritySpec, Misfit, resolve

ID_LIST = tuple(range(0x10, 0x20))


def message(*signals: Signal, length: int = 8) -> Message:
    return Message(0x2A5, "M", length, list(signals), strict=True)


def sig(name: str, start: int, length: int, order: str = "little_endian") -> Signal:
    return Signal(name, start, length, byte_order=order)


DATA = sig("DATA", 32, 16)
CASES = {  # scheme: (message, spec, counter cycle)
    "e2e-p1": (message(sig("CRC", 0, 8), sig("Counter", 8, 4), DATA),
               IntegritySpec("e2e-p1", data_id=0x1234), 15),
    "e2e-p2": (message(sig("CRC", 0, 8), sig("Counter", 8, 4), DATA),
               IntegritySpec("e2e-p2", data_id_list=ID_LIST), 16),
    "e2e-p5": (message(sig("CRC", 0, 16), sig("Counter", 16, 8), DATA),
               IntegritySpec("e2e-p5", data_id=0x0321), 256),
    "counter": (message(sig("COUNTER", 60, 4), DATA), IntegritySpec("counter"), 16),
    "sedan-sum8": (message(sig("COUNTER", 51, 4, "big_endian"),
                           sig("CHECKSUM", 63, 8, "big_endian"), DATA),
                   IntegritySpec("sedan-sum8"), 16),
}


@pytest.mark.parametrize("scheme", sorted(CASES))
@given(payload=st.binary(min_size=8, max_size=8), counter=st.integers(0, 1000))
def test_a_protected_payload_passes_with_its_counter(scheme: str, payload: bytes,
                                                     counter: int) -> None:
    msg, spec, cycle = CASES[scheme]
    integrity = resolve(msg, spec)
    assert integrity.modulo == cycle
    data = bytearray(payload)
    integrity.protect(data, counter, msg.frame_id)
    assert integrity.check(data, msg.frame_id) == (None, counter % cycle)


@pytest.mark.parametrize("scheme", sorted(set(CASES) - {"counter"}))
@given(payload=st.binary(min_size=8, max_size=8), bit=st.integers(32, 47))
def test_one_data_bit_changed_fails_the_checksum(scheme: str, payload: bytes,
                                                 bit: int) -> None:
    msg, spec, _cycle = CASES[scheme]
    integrity = resolve(msg, spec)
    data = bytearray(payload)
    integrity.protect(data, 3, msg.frame_id)
    data[bit // 8] ^= 1 << (bit % 8)
    assert integrity.check(data, msg.frame_id)[0] == "crc"


def test_the_sum8_plug_in_sums_the_address_the_length_and_the_bytes() -> None:
    msg, spec, _cycle = CASES["sedan-sum8"]
    data = bytearray(b"\x01\x02\x03\x04\x05\x06\x00\x00")
    resolve(msg, spec).protect(data, 0, msg.frame_id)
    assert data[7] == (1 + 2 + 3 + 4 + 5 + 6 + 0xA5 + 0x02 + 8) & 0xFF


def test_profile_1_over_the_contract_is_the_contracts_own_header() -> None:
    codec = Codec()
    msg = load_database().get_message_by_name("ACC_SETPOINT")
    integrity = resolve(msg, IntegritySpec("e2e-p1"))  # the data ID from the DBC attribute
    value = AccelSetpoint(2, True, False, -1.25)
    for counter in range(20):
        payload = codec.encode("ACC_SETPOINT", value, counter)
        mine = bytearray(payload)
        mine[0] = 0
        mine[1] &= 0xF0
        integrity.protect(mine, counter, msg.frame_id)
        assert bytes(mine) == payload


def test_profile_1_says_counter_15_is_invalid() -> None:
    msg, spec, _cycle = CASES["e2e-p1"]
    integrity = resolve(msg, spec)
    data = bytearray(8)
    integrity.protect(data, 0, msg.frame_id)
    data[1] |= 0x0F
    assert integrity.check(data, msg.frame_id)[0] == "counter"


@pytest.mark.parametrize(("msg", "spec", "why"), [
    (message(sig("CRC", 8, 8), sig("Counter", 0, 4)), IntegritySpec("e2e-p1", data_id=1),
     "e2e-p1 needs its counter at 16|4 little-endian, the DBC has Counter at 0|4"),
    (message(sig("CRC", 0, 8), sig("Counter", 8, 4)), IntegritySpec("e2e-p1"),
     "e2e-p1 needs a data_id (in the profile or the DBC's E2EDataID)"),
    (message(sig("CRC", 0, 8), sig("Counter", 8, 4)), IntegritySpec("e2e-p2"),
     "e2e-p2 needs data_id_list: 16 byte values, one per counter value"),
    (message(sig("CRC", 0, 8), sig("Counter", 8, 8)), IntegritySpec("e2e-p5", data_id=1),
     "e2e-p5 needs its CRC at 0|16 little-endian, the DBC has CRC at 0|8"),
    (message(DATA), IntegritySpec("counter"),
     "has no counter signal (name it with counter: SIGNAL)"),
    (message(sig("COUNTER", 0, 4), DATA), IntegritySpec("counter", counter="ALIVE"),
     "has no counter signal 'ALIVE'"),
    (message(sig("CHECKSUM", 0, 4), DATA), IntegritySpec("sedan-sum8"),
     "checksum sedan-sum8 is 8 bits unsigned, the DBC's CHECKSUM is 4 bits"),
    (message(DATA), IntegritySpec("no-such-sum"), "unknown integrity scheme 'no-such-sum'"),
])
def test_a_scheme_that_does_not_fit_says_why(msg: Message, spec: IntegritySpec,
                                             why: str) -> None:
    with pytest.raises(Misfit) as err:
        resolve(msg, spec)
    assert why in str(err.value)
    assert "\n" not in str(err.value)
