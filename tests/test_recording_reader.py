"""``cacc.recording`` reads candump -L files as python-can's ``can.LogReader`` does (its own
parser, five times faster): every data frame with its channel, time, ID and payload, error
and remote frames skipped, extended IDs and CAN FD too, ``.gz`` as well; a line that is not
candump is one error naming its file and line."""

from __future__ import annotations

import gzip
from pathlib import Path

import can
import pytest

from cacc.errors import ConfigError
from cacc.recording import merged

from .conftest import ROOT

LOG = ROOT / "tests" / "data" / "experiment-2-vcan1.log.gz"

LINES = """(1700000000.000100) vcan1 110#0011223344556677 R
(1700000000.000200) vcan1 1ABCDEF0#DEADBEEF
(1700000000.000300) vcan1 20000080#0000000000000000
(1700000000.000400) vcan1 123#R

(1700000000.000500) vcan2 7FF#
(1700000000.000600) can0 321##1112233
(1700000000.000700) vcan1 210#0102 T
"""


def by_python_can(path: Path) -> list[tuple[str, float, int, bytes]]:
    with can.LogReader(str(path)) as reader:
        return [(str(m.channel), float(m.timestamp), m.arbitration_id, bytes(m.data))
                for m in reader if not (m.is_error_frame or m.is_remote_frame)]


def test_the_committed_recording_reads_as_python_can_reads_it():
    assert merged([LOG]) == by_python_can(LOG)


@pytest.mark.parametrize("suffix", [".log", ".log.gz"])
def test_every_kind_of_line(tmp_path: Path, suffix: str):
    path = tmp_path / f"x{suffix}"
    if suffix.endswith(".gz"):
        with gzip.open(path, "wt") as f:
            f.write(LINES)
    else:
        path.write_text(LINES)
    got = merged([path])
    assert got == by_python_can(path)
    assert [(c, fid, data) for c, _t, fid, data in got] == [
        ("vcan1", 0x110, bytes.fromhex("0011223344556677")),
        ("vcan1", 0x1ABCDEF0, bytes.fromhex("DEADBEEF")),  # extended
        ("vcan2", 0x7FF, b""), ("can0", 0x321, bytes.fromhex("112233")),  # FD
        ("vcan1", 0x210, b"\x01\x02")]


@pytest.mark.parametrize("line", ["this is not candump", "(12.5) vcan1 110", "12.5 vcan1 110#00",
                                  "(12.5) vcan1 11#00", "(x) vcan1 110#00",
                                  "(12.5) vcan1 110#0G", "(12.5) vcan1"])
def test_a_line_that_is_not_candump_is_one_error_naming_it(tmp_path: Path, line: str):
    path = tmp_path / "bad.log"
    path.write_text(f"(1.0) vcan1 110#00\n{line}\n")
    with pytest.raises(ConfigError, match=r"bad.log: line 2: not a candump -L recording"):
        merged([path])
