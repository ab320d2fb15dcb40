"""The VM stage's time scale follows its CPUs' speed (``cacc_hil.platform.pace``)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from cacc_hil.platform import pace
from cacc_hil.suites.vcan_stage import main as stage_main
from cacc_hil.suites.vcan_stage import scenario_pace


@pytest.mark.parametrize(("rate", "scale", "capped"), [
    (2400.0, 12.0, False),  # faster than the reference: never below the base
    (1200.0, 12.0, False),  # at the reference
    (1180.0, 12.5, False),  # a little slower: rounded up to the next half
    (800.0, 18.0, False),   # a busy process beside qemu
    (300.0, 40.0, True),    # wants 48x: held at the cap, and says so
    (0.0, 40.0, True),      # no rate at all: the cap
])
def test_the_scale_stretches_by_how_much_slower_the_cpus_run(rate, scale, capped):
    p = pace.time_scale_for(rate, reference=1200.0, base=12.0, cap=40.0)
    assert (p.time_scale, p.capped) == (scale, capped)


@given(st.floats(1.0, 1e5), st.floats(1.0, 1e5))
def test_a_slower_machine_never_gets_a_smaller_scale(a, b):
    slow, fast = sorted((a, b))
    s = pace.time_scale_for(slow, 1200.0, 12.0, 1e9).time_scale
    f = pace.time_scale_for(fast, 1200.0, 12.0, 1e9).time_scale
    assert s >= f >= 12.0
    assert math.isclose(s / pace.STEP, round(s / pace.STEP))
    assert s >= 12.0 * 1200.0 / slow - 1e-9


def test_the_rate_is_measured_on_every_worker_at_once():
    rate = pace.cpu_rate(workers=2, wakes=10)
    assert rate > 0


def test_without_a_reference_the_stage_measures_nothing():
    assert scenario_pace(12.0, None, 40.0) is None


def test_with_a_reference_the_stage_measures_first():
    p = scenario_pace(1.0, 1e12, 40.0)  # a reference no machine reaches
    assert p is not None and p.rate > 0 and p.time_scale == 40.0 and p.capped


def test_the_cli_prints_the_rate(capsys):
    assert pace.main(["--workers", "1", "--wakes", "5"]) == 0
    assert "loop rounds/s per CPU" in capsys.readouterr().out


def test_the_stage_cli_takes_a_reference(capsys):
    with pytest.raises(SystemExit):
        stage_main(["--help"])
    assert "--pace-reference" in capsys.readouterr().out


@pytest.mark.parametrize("bad", ["paper-5", "=12", "paper-5=x", "paper-5=0"])
def test_a_scenario_scale_must_name_a_scenario_and_a_positive_scale(bad, capsys):
    with pytest.raises(SystemExit):
        stage_main(["--out", "unused", "--scale", bad])
    assert "expected NAME=K" in capsys.readouterr().err


def test_the_vm_gives_each_scenario_its_own_scale_and_the_reference(tmp_path):
    from cacc_hil.suites import vm
    if vm.kernel()[0] is None or vm._bin("vng") is None:
        pytest.skip("no VM tooling to build the command with")
    inner = vm.command(tmp_path)[-1]
    for name, k in vm.TIME_SCALES.items():
        assert (f"--scenario {name} --scale {name}={k:g}" in inner) == (name in vm.VM_SCENARIOS)
    asked = vm.command(tmp_path, {"experiment-2": 6.0})[-1]
    assert "--scenario experiment-2 --scale experiment-2=6" in asked and "paper-5" not in asked
    assert f"--pace-reference {vm.PACE_REFERENCE:g}" in inner
    assert f"--attempts {vm.ATTEMPTS}" in inner
    assert "--pace-reference" not in vm.command(tmp_path, pace_reference=None)[-1]


def test_a_worker_that_hangs_is_given_up_on_within_the_timeout():
    import subprocess
    import sys
    import time

    proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"],
                            stdout=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    try:
        with pytest.raises(RuntimeError, match=r"no answer in 0\.5 s"):
            pace._last_line(proc, 0.5)
        assert time.monotonic() - t0 < 30
    finally:
        proc.kill()
        proc.wait()
