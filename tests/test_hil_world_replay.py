"""The HIL's world is a pure step: fed again, with no bus and no clock, the inputs its shell
gave it in a bench run (``hil_inputs.npz``), it gives that run's trajectories bit for bit,
and the same drive-by-wire events and mode changes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cacc.contract import Codec
from cacc_hil.hil_records import DbwEvent, ModeChange, read_summary
from cacc_hil.world.journal import DATA_BYTES, Journal, replay
from cacc_hil.world.parts import TRAJECTORIES

pytestmark = [pytest.mark.processes, pytest.mark.slow]


@pytest.mark.parametrize("fixture", ["paper5", "experiment2"])
def test_a_bench_run_replays_bit_for_bit(fixture, request):
    run, _report = request.getfixturevalue(fixture)
    journal = Journal.load(run.out)
    assert len(journal) > 1000
    world = replay(run.scenario, journal)
    got = world.trajectories()
    with np.load(run.out / "hil_trajectories.npz") as recorded:
        for k in ("t", *TRAJECTORIES, "s"):
            assert np.array_equal(got[k], recorded[k], equal_nan=True), k
    hil = read_summary(run.out)
    assert world.complete and hil.complete
    events = [DbwEvent(i + 1, round(t - (world.t_start or 0.0), 3), c.value, e)
              for i, f in enumerate(world.followers) for t, c, e in f.dbw.events]
    assert events == hil.dbw_events
    assert [ModeChange(round(t, 3), v, m) for t, v, m in world.mode_changes] == hil.mode_changes


def test_a_changed_input_changes_the_replay(paper5):
    """The replay reads its inputs: one engaged setpoint, 0.1 m/s^2 higher (a valid frame,
    its counter and CRC intact), moves the follower that got it."""
    run, _report = paper5
    journal = Journal.load(run.out)
    codec = Codec()
    sid = codec.frame_id("ACC_SETPOINT")
    rows = [r for r in range(len(journal)) if journal.frame_id[r] == sid
            and codec.decode(sid, _data(journal, r)).value.engaged]
    r = rows[len(rows) // 2]
    rec = codec.decode(sid, _data(journal, r))
    value = replace(rec.value, accel_cmd=rec.value.accel_cmd + 0.1)
    changed = codec.encode("ACC_SETPOINT", value, rec.counter or 0)
    journal.data[r * DATA_BYTES:r * DATA_BYTES + len(changed)] = changed
    got = replay(run.scenario, journal).trajectories()
    vehicle = journal.channel[r] + 1
    with np.load(run.out / "hil_trajectories.npz") as recorded:
        assert not np.array_equal(got["x"][:, vehicle], recorded["x"][:, vehicle])
        assert np.array_equal(got["x"][:, :vehicle], recorded["x"][:, :vehicle])


def _data(journal: Journal, r: int) -> bytes:
    return bytes(journal.data[r * DATA_BYTES:r * DATA_BYTES + journal.dlc[r]])
