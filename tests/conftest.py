from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"


@pytest.fixture(scope="session")
def vehicle_configs() -> list[Path]:
    return [CONFIG / f"vehicle{i}.yaml" for i in range(1, 5)]


@pytest.fixture
def bus_server():
    """A python-can-remote server on 127.0.0.1 for one channel; yields its URL."""
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "cacc_hil.busserver", "--channel",
                             "test"], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        url = proc.stdout.readline().strip()
        assert url.startswith("ws://127.0.0.1:"), url
        yield url
    finally:
        proc.terminate()
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
