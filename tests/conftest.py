from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import settings

from cacc_hil.bus.wire import is_relay_address

# Tests assert behaviour, never wall-clock time: hypothesis' per-example deadline would fail
# a property in one of this host's slow hours (or beside a busy process), not a behaviour.
settings.register_profile("behaviour", deadline=None)
settings.load_profile("behaviour")

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"


@pytest.fixture(scope="session")
def vehicle_configs() -> list[Path]:
    return [CONFIG / f"vehicle{i}.yaml" for i in range(1, 5)]


def start_relay(tmp_path, tcp: bool = False):  # type: ignore[no-untyped-def]
    """The bench's relay with channels "test" and "other", recording into tmp_path/rec, on
    its abstract Unix socket (with ``tcp``, on 127.0.0.1); yields (process, address).
    Stopped with SIGTERM (it flushes then)."""
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "cacc_hil.bus.relay", "--channel", "test",
                             "--channel", "other", "--record", str(tmp_path / "rec")]
                            + (["--tcp"] if tcp else []),
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        address = proc.stdout.readline().strip()
        assert is_relay_address(address, tcp), address
        yield proc, address
    finally:
        proc.terminate()
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture(scope="session")
def monitored_paper5(tmp_path_factory):  # type: ignore[no-untyped-def]
    """A clean bench run of paper-5 with the monitor reading its buses, headless, as ``cacc
    bench --monitor`` runs it: (BenchRun, BenchReport, PlatoonView). One run serves both the
    monitor's tests and every test of the bench's own (``paper5``): the monitor is one more
    reader of the relay, and the run must be as valid as without it."""
    from cacc.scenario import load_scenario
    from cacc_hil.bench_monitor import run_monitored

    from .benchruns import clean_run

    def once(on_buses, _say):  # type: ignore[no-untyped-def]
        return clean_run("paper-5", lambda a: tmp_path_factory.mktemp(f"bench-paper-5-{a}"),
                         on_buses=on_buses)

    (run, report), _said, view = run_monitored(load_scenario("paper-5"), once, headless=True)
    return run, report, view


@pytest.fixture(scope="session")
def paper5(monitored_paper5):  # type: ignore[no-untyped-def]
    """A clean bench run of paper-5: (BenchRun, BenchReport), shared by every test file."""
    run, report, _view = monitored_paper5
    return run, report


@pytest.fixture(scope="session")
def bench_pool(request, tmp_path_factory):  # type: ignore[no-untyped-def]
    """The session's bench runs that need not run alone, made two at a time at the first
    test that asks for one (``tests/benchpool.py``)."""
    from .benchpool import BenchPool, bench_runner, jobs_here, wanted

    keys = wanted(item.fixturenames for item in request.session.items)
    return BenchPool(keys, bench_runner(lambda name: tmp_path_factory.mktemp(name)),
                     jobs_here())


@pytest.fixture(scope="session")
def experiment2(bench_pool):  # type: ignore[no-untyped-def]
    return bench_pool.get("experiment-2")


@pytest.fixture
def relay(tmp_path):
    """The relay as the bench starts it (its Unix socket): (process, address)."""
    yield from start_relay(tmp_path)


@pytest.fixture
def bus_server(relay):
    """One cross-process channel, as ``caccd --interface cacc-relay --channel`` takes it."""
    return f"{relay[1]}/test"


@pytest.fixture
def h():  # type: ignore[no-untyped-def]
    """A daemon Service on a virtual bus, ticked by hand (``tests/harness.py``)."""
    from .harness import Harness

    harness = Harness()
    yield harness
    harness.close()
