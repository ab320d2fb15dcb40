"""What the code takes from the DBC: counter and sequence widths, the node name, and the
Mode value table, which must equal the code's ``Mode`` or the codec refuses to load."""

from __future__ import annotations

import pytest

from cacc.contract import Codec, default_dbc_path, load_database
from cacc.errors import ContractError
from cacc.modes import Mode

TEXT = default_dbc_path().read_text(encoding="utf-8")


def codec_of(tmp_path, text: str) -> Codec:
    path = tmp_path / "changed.dbc"
    path.write_text(text, encoding="utf-8")
    return Codec(load_database(str(path)))


def test_the_widths_come_from_the_signals():
    c = Codec()
    assert c.counter_modulo == 15  # 4-bit E2E profile 1 counter, 15 reserved
    assert c.modulo("V2V_OUT", "SeqNr") == c.modulo("V2V_IN", "SeqNr") == 256
    assert c.modulo("CACC_STATUS", "RxCount") == 64
    assert c.sender("ACC_SETPOINT") == "CACC"


def test_a_wider_sequence_number_in_the_dbc_is_what_the_code_wraps_at(tmp_path):
    text = TEXT.replace("SG_ RxCount : 26|6@1+ (1,0) [0|63]", "SG_ RxCount : 26|5@1+ (1,0) [0|31]")
    assert text != TEXT
    assert codec_of(tmp_path, text).modulo("CACC_STATUS", "RxCount") == 32


def test_the_node_name_is_the_dbcs(tmp_path):
    text = TEXT.replace("BO_ 256 ACC_SETPOINT: 8 CACC", "BO_ 256 ACC_SETPOINT: 8 PLATOON_PC")
    text = text.replace("BU_: CACC ", "BU_: CACC PLATOON_PC ")
    assert codec_of(tmp_path, text).sender("ACC_SETPOINT") == "PLATOON_PC"


def test_the_mode_value_table_is_checked_when_the_codec_loads(tmp_path):
    text = TEXT.replace('VAL_ 784 Mode 0 "OFF" 1 "STANDBY" 2 "CACC" 3 "ACC_FALLBACK" 4 "SAFE_STOP"',
                        'VAL_ 784 Mode 0 "OFF" 1 "STANDBY" 2 "ACC_FALLBACK" 3 "CACC" 4 "SAFE_STOP"')
    assert text != TEXT
    with pytest.raises(ContractError, match=r"CACC_STATUS\.Mode: the DBC.s value table"):
        codec_of(tmp_path, text)


def test_the_shipped_value_table_is_mode():
    sig = Codec().db.get_message_by_name("ACC_SETPOINT").get_signal_by_name("Mode")
    assert {int(k): str(v) for k, v in sig.choices.items()} == {int(m): m.name for m in Mode}


def test_a_counter_range_that_is_not_e2e_profile_1_is_refused(tmp_path):
    text = TEXT.replace('SG_ Counter : 8|4@1+ (1,0) [0|14] "" DBW',
                        'SG_ Counter : 8|4@1+ (1,0) [0|15] "" DBW', 1)
    assert text != TEXT
    with pytest.raises(ContractError, match="E2E profile 1 needs"):
        codec_of(tmp_path, text)
