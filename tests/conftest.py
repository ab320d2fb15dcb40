from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"


@pytest.fixture(scope="session")
def vehicle_configs() -> list[Path]:
    return [CONFIG / f"vehicle{i}.yaml" for i in range(1, 5)]
