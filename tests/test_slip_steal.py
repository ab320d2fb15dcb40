"""A slip's line names the share of the CPUs' time the hypervisor took (steal).

"busy" is all time not idle, steal included: on a crowded host a run can be 80 % busy with
half of it stolen, and the line says so beside the bench's own cores.
"""

from __future__ import annotations

import pytest

from cacc_hil.platform import load
from cacc_hil.report.render import slip_text
from cacc_hil.report.tables import Slip, SlipLoad

CASES = [  # (load around the slip, expected part, part that must not appear)
    (SlipLoad(0.82, None, 0.77, 0.4, 0),
     "(CPUs 82% busy, 40% stolen by the host, bench 0.77 cores)", None),
    (SlipLoad(0.45, None, 0.64, 0.0, 0), "(CPUs 45% busy, bench 0.64 cores)", "stolen"),
]


@pytest.mark.parametrize(("ld", "shown", "absent"), CASES)
def test_the_slip_line_shows_steal_when_there_was_any(ld, shown, absent):
    text = slip_text(Slip("sensor frames on vcan1", 0.93, 45.0, True, load.STOLEN, ld))
    assert shown in text
    if absent:
        assert absent not in text


def test_the_window_reads_steal_as_a_share_of_all_cpus():
    a = load.MachineSample(0.0, idle=0.0, steal=0.0, waiting=None, procs={})
    b = load.MachineSample(1.0, idle=0.4 * load.CPUS, steal=0.3 * load.CPUS, waiting=None, procs={})
    w = load.window([a, b], 0.0, 1.0)
    assert w is not None
    assert w.steal == pytest.approx(0.3)
    assert w.busy == pytest.approx(0.6)  # steal is inside busy
