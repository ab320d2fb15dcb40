"""The report reads candump -L captures with its own lean reader (``capture_index``): the
same arbitration ids and timestamps as python-can's ``can.LogReader``, for every kind of line
candump writes, and frame counts per message as before."""

from __future__ import annotations

import time
from pathlib import Path

import can
import numpy as np
import pytest

from cacc.contract import Codec
from cacc_hil.report.parse import capture_index, channel_frames

LINES = {
    "standard": "(1797334963.213343) vcan1 100#AF04000000000000",
    "extended": "(1797334963.213400) vcan1 18DAF110#0102",
    "remote": "(1797334963.213500) vcan1 123#R",
    "remote with dlc": "(1797334963.213600) vcan1 123#R8",
    "empty payload": "(1797334963.213700) vcan1 310#",
    "error frame": "(1797334963.213800) vcan1 200000A0#0000000000000000",
    "CAN FD": "(1797334963.213900) vcan1 101##1" + "00" * 12,
    "rx flag": "(1797334963.214000) vcan1 102#1122 R",
    "tx flag": "(1797334963.214100) vcan1 103#1122 T",
}


@pytest.mark.parametrize("kind", list(LINES))
def test_each_kind_of_line_reads_as_python_can_reads_it(tmp_path: Path, kind: str):
    log = tmp_path / "vcan1.log"
    log.write_text(f"{LINES[kind]}\n\n{LINES['standard']}\n")
    ids, stamps = capture_index(log)
    want = list(can.LogReader(str(log)))
    assert ids.tolist() == [m.arbitration_id for m in want]
    assert stamps.tolist() == [m.timestamp for m in want]


def test_frame_counts_per_message_are_python_cans(tmp_path: Path):
    codec = Codec()
    log = tmp_path / "vcan2.log"
    log.write_text("\n".join(LINES.values()) + "\n")
    want: dict[str, int] = {}
    for m in can.LogReader(str(log)):
        name = codec.name_of(m.arbitration_id) or hex(m.arbitration_id)
        want[name] = want.get(name, 0) + 1
    assert channel_frames(log, codec) == dict(sorted(want.items()))


def test_a_capture_that_grew_is_read_again(tmp_path: Path):
    log = tmp_path / "vcan3.log"
    log.write_text(LINES["standard"] + "\n")
    assert capture_index(log)[0].size == 1
    time.sleep(0.01)  # a new modification time even on coarse clocks
    log.write_text(LINES["standard"] + "\n" + LINES["extended"] + "\n")
    ids, stamps = capture_index(log)
    assert ids.tolist() == [0x100, 0x18DAF110] and np.all(np.diff(stamps) > 0)
