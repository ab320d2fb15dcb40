"""The benchmarks under ``bench/`` as modules, for the tests of their judging and repeats
(``bench/`` is a folder of scripts, not a package)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "bench"  # on the tests' path (pyproject's pythonpath), as for a script


def tool(name: str) -> ModuleType:
    """``bench/<name>.py``, loaded afresh."""
    spec = importlib.util.spec_from_file_location(name, BENCH / f"{name}.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod  # where dataclasses look up a module's annotations
    spec.loader.exec_module(mod)
    return mod


def headroom_run(**fields: Any) -> Any:
    """A ``result_records.HeadroomRun`` with a calm run's figures but for ``fields``."""
    from result_records import HeadroomRun

    calm: dict[str, Any] = dict(
        bus="relay", sched_fifo=50, cpu_dma_latency=0, cpu_dma_latency_note="held",
        bench_cores=0.4, cpu_seconds={"hil": 4.0}, machine_busy=0.3, steal=0.0,
        hil_late_slots=0, hil_slots=3000, hil_late_percent=0.0, hil_late_in_freezes=0,
        missed_ticks=0, missed_ticks_frozen=0, machine_froze=False, overloads=0,
        problems=[], valid=True)
    return HeadroomRun(**(calm | fields))


def floor(late: int, us: int | None, wakes: int = 3000) -> Any:
    from result_records import WakeFloor

    return WakeFloor(wakes, late, True, us)


def headroom(busy: list[Any], discarded: list[Any] | None = None, **fields: Any) -> Any:
    """A ``result_records.HeadroomResult`` over ``busy`` (and ``discarded``) runs, its idle
    runs calm."""
    from result_records import HeadroomResult

    idle = [headroom_run(bus=b) for b in ("relay", "relay-tcp", "remote")]
    doc: dict[str, Any] = dict(
        machine="test", idle=idle, idle_unheld=headroom_run(cpu_dma_latency=None),
        wake_floor=floor(6, None), wake_floor_held=floor(7, 0), wake_floor_busy=floor(60, 0),
        busy=busy, busy_discarded=discarded or [])
    return HeadroomResult(**(doc | fields))
