"""The fault catalogue on the bench (real processes): every fault kind has its scenario, and
each is detected within its bound with the envelope held.

One ~12 s bench run per fault, four at a time on the relay (about three and a half
minutes; one at a time on native vcan). A run that hit a platform stall of this machine,
and nothing the bench did, is repeated (up to catalogue.ATTEMPTS times).
"""

from __future__ import annotations

import re

import pytest

from cacc.faults import KINDS
from cacc.scenario import load_scenario
from cacc.traffic import ROAD_KINDS
from cacc_hil.suites.catalogue import catalogue_files, one_cause, run_catalogue, write

from .conftest import ROOT

pytestmark = [pytest.mark.processes, pytest.mark.slow]

# faults run at once, one follower each: ~0.2 cores a bench, the machine 0.2-0.7 busy with
# four; so run, idle and beside one busy process, every detection stayed within a tick of
# its time two at a time (docs/faults.md)
JOBS = 4


def test_every_fault_kind_and_road_event_has_a_catalogue_scenario_with_expectations():
    scenarios = [load_scenario(str(p)) for p in catalogue_files()]
    assert {s.faults[0].kind for s in scenarios if s.faults} == set(KINDS)
    assert {ev.kind for s in scenarios for ev in s.road} == set(ROAD_KINDS)
    for s in scenarios:
        assert s.expect is not None and one_cause(s), s.name


def test_the_readme_table_lists_the_current_catalogue():
    table = (ROOT / "FAULTS.md").read_text()
    listed = {n for n in re.findall(r"^\| ([a-z0-9-]+) \|", table, flags=re.M)
              if re.search("[a-z]", n)} - {"fault"}
    names = {load_scenario(str(p)).name.removeprefix("fault-") for p in catalogue_files()}
    assert listed == names, "regenerate with: cacc bench --faults --out out/faults --table " \
                            "FAULTS.md"
    assert "[fault catalogue](FAULTS.md)" in (ROOT / "README.md").read_text()


@pytest.fixture(scope="module")
def rows(tmp_path_factory):  # type: ignore[no-untyped-def]
    # four benches at once: each detection bound must hold beside the others' load
    return run_catalogue(tmp_path_factory.mktemp("faults"), jobs=JOBS)


def test_every_emulable_fault_passes(rows):
    failed = {r.name: r.problems for r in rows if r.supported and not r.passed}
    assert not failed


def test_each_fault_really_happened_and_detection_is_measured(rows):
    for r in rows:
        if not r.supported:
            continue
        assert r.evidence and "touched 0" not in r.evidence and " 0 frames" not in r.evidence
        assert (r.detection_s is not None) == (r.reaction != "none"), r.name


def test_the_table_is_generated_from_the_runs(rows, tmp_path):
    text = write(rows, tmp_path)
    for r in rows:
        assert f"| {r.name} |" in text
        if r.detection_s is not None:
            assert f"{r.detection_s * 1000:.0f} ms" in text
    assert (tmp_path / "faults.json").exists()
