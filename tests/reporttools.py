"""The report's tables as the tests build them (``cacc_hil.report.tables``)."""

from __future__ import annotations

from typing import Any

from cacc.modes import Code
from cacc_hil.report.tables import DaemonLog, DaemonMode, OverrunAt


def daemon_log(mode_changes: list[DaemonMode] | None = None,
               overruns_at: list[tuple[float, int]] | None = None, **fields: Any) -> DaemonLog:
    """A daemon's log with these mode changes and overruns (wall, missed), nothing else."""
    base: dict[str, Any] = dict(
        late_p50_ms=None, late_p99_ms=None, late_max_ms=None, compute_p99_ms=None,
        overruns=None, longest_stall=None, sent=None, send_failures=None, v2v_filled=None,
        mode_changes=mode_changes or [],
        overruns_at=[OverrunAt(w, m) for w, m in overruns_at or []], errors=[],
        lock_memory=None)
    return DaemonLog(**(base | fields))


def mode(to: str, code: Code, wall: float | None = None, reason: str = "",
         previous: str = "CACC", tick: int = 1, due_mono: float | None = None) -> DaemonMode:
    return DaemonMode(tick, previous, to, reason or code.value.lower(), code.value, wall,
                      due_mono)


def scenario_result(**fields: Any) -> Any:
    """A passed ``suites.stage_record.ScenarioResult`` of paper-5 but for ``fields``."""
    from cacc_hil.suites.stage_record import ScenarioResult

    base: dict[str, Any] = dict(scenario="paper-5", valid=True, machine_spoiled=False,
                                problems=[], platform_stalls=[], overloads=[],
                                wall_seconds=300.0, time_scale=1.0, duration=60.0)
    return ScenarioResult(**(base | fields))


def stage(scenarios: dict[str, Any], ok: bool | None = True) -> Any:
    """A ``suites.stage_record.Stage`` of these scenario results."""
    from cacc_hil.suites.stage_record import RawSocketProbe, Stage

    return Stage(wall_seconds=600.0, kernel="6.1.0-test", short=False,
                 time_scales={n: r.time_scale for n, r in scenarios.items()},
                 raw_can_socket_without_capabilities=RawSocketProbe(ok, output="ok"),
                 softirq_fifo=None, scenarios=scenarios)
