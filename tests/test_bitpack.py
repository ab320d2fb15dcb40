"""The compiled layouts pack and unpack bit for bit as cantools does, and step aside where
they cannot."""

from __future__ import annotations

import math

import cantools
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cacc.bitpack import CALL, IDENTITY, LINEAR, Layout
from cacc.contract import Codec, load_database

# every scaling cantools distinguishes, signed and unsigned, an odd length and an odd start
SYNTHETIC = """VERSION ""
BS_:
BU_: A B
BO_ 1 MIXED: 8 A
 SG_ Plain : 0|3@1+ (1,0) [0|7] "" B
 SG_ Signed : 3|13@1- (0.01,-2.5) [-43.46|38.41] "" B
 SG_ IntScale : 16|8@1+ (2,10) [10|520] "" B
 SG_ Named : 24|4@1+ (1,0) [0|15] "" B
 SG_ Neg : 28|20@1- (0.125,0) [-65536|65535.875] "" B
 SG_ Top : 48|16@1+ (0.5,100) [100|32867.5] "" B
BO_ 2 SHORT: 3 A
 SG_ S : 1|17@1- (0.001,0) [-65.536|65.535] "" B
BO_ 3 MOTOROLA: 8 A
 SG_ M : 7|16@0+ (1,0) [0|65535] "" B
BO_ 4 FLOATING: 8 A
 SG_ F : 0|32@1- (1,0) [-1000|1000] "" B
BO_ 5 MUX: 8 A
 SG_ Sel M : 0|8@1+ (1,0) [0|255] "" B
 SG_ X m0 : 8|8@1+ (1,0) [0|255] "" B
BO_ 6 WIDE_RANGE: 8 A
 SG_ W : 0|8@1+ (1,0) [0|300] "" B
BO_ 7 NO_RANGE: 8 A
 SG_ N : 0|8@1+ (1,0) [0|0] "" B
VAL_ 1 Named 0 "OFF" 1 "ON" 15 "ERROR" ;
SIG_VALTYPE_ 4 F : 1;
"""
DB = cantools.database.load_string(SYNTHETIC, database_format="dbc", strict=False)


def _layouts():
    """Every message with a layout, of the shipped DBC and the synthetic one."""
    for db in (load_database(), DB):
        for m in db.messages:
            names = [s.name for s in m.signals]
            layout = Layout.of(m, names)
            if layout is not None:
                yield m, names, layout


MESSAGES = list(_layouts())


def test_every_scaling_is_covered():
    kinds = {b.kind for _m, _n, layout in MESSAGES for b in layout.bits}
    assert kinds == {IDENTITY, LINEAR, CALL}
    assert {m.name for m, _n, _l in MESSAGES} >= {"MIXED", "SHORT", "ACC_SETPOINT",
                                                   "CACC_STATUS", "V2V_IN"}


def test_every_shipped_message_is_compiled():
    codec = Codec()
    for name in ("ACC_SETPOINT", "RADAR_TARGET", "WHEEL_SPEED", "IMU_ACCEL", "V2V_IN",
                 "V2V_OUT", "DRIVER_HMI", "CACC_STATUS", "CACC_TICK_STATS"):
        spec = codec._by_name[name]
        assert spec.packer is not None and spec.unpacker is not None, name


@pytest.mark.parametrize("name", ["MOTOROLA", "FLOATING", "MUX", "WIDE_RANGE"])
def test_what_cantools_alone_can_do_gets_no_layout(name):
    m = DB.get_message_by_name(name)
    assert Layout.of(m, [s.name for s in m.signals]) is None


def _in_range(draw, sig) -> float:
    lo, hi = float(sig.minimum), float(sig.maximum)
    x = draw(st.floats(lo, hi, allow_nan=False))
    # a whole number of raw steps, as a clamped physical value mostly is not: both
    return x if draw(st.booleans()) else round((x - sig.offset) / sig.scale) * sig.scale \
        + sig.offset


@st.composite
def packed_cases(draw):
    m, names, layout = draw(st.sampled_from(MESSAGES))
    values = [min(max(_in_range(draw, m.get_signal_by_name(n)), float(
        m.get_signal_by_name(n).minimum)), float(m.get_signal_by_name(n).maximum))
        for n in names]
    return m, names, layout, values


@settings(max_examples=400, deadline=None)
@given(packed_cases())
def test_pack_is_cantools_encode(case):
    m, names, layout, values = case
    want = m.encode(dict(zip(names, values, strict=True)), strict=False, padding=False)
    assert bytes(layout.pack(values)) == want


@settings(max_examples=400, deadline=None)
@given(st.sampled_from(MESSAGES), st.data())
def test_unpack_is_cantools_decode(message, data):
    m, names, layout = message
    payload = data.draw(st.binary(min_size=m.length, max_size=m.length))
    want = m.decode(payload, decode_choices=False, scaling=True)
    got = layout.unpack(payload)
    for n, v in zip(names, got, strict=True):
        assert v == want[n] and type(v) is type(want[n]), n
        assert math.isfinite(v)


def test_a_subset_of_signals_unpacks_in_the_order_asked():
    m = DB.get_message_by_name("MIXED")
    layout = Layout.of(m, ["Top", "Plain"])
    assert layout is not None
    payload = bytes(range(1, 9))
    want = m.decode(payload, decode_choices=False)
    assert layout.unpack(payload) == [want["Top"], want["Plain"]]
