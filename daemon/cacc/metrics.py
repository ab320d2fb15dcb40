"""Figures of merit of a platoon run, shared by the simulator and the HIL bench report."""

from __future__ import annotations

from typing import Any

import numpy as np

from .sim import SimResult


def speed_errors(v: np.ndarray) -> np.ndarray:
    """v_i - v_0(end): each vehicle's error against the leader's final speed, (K, N+1)."""
    return v - v[-1, 0]


def platoon_metrics(t: np.ndarray, v: np.ndarray, s: np.ndarray, standstill: list[float],
                    headway: list[float]) -> dict[str, Any]:
    """``vehicles`` (per vehicle id: speed_error_l2, speed_error_peak, final_spacing_error) and
    ``string_ratios`` ||e_i||_2 / ||e_{i-1}||_2 wherever the predecessor's error is not zero."""
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    e = speed_errors(v)
    l2 = np.sqrt(np.sum(e * e, axis=0) * dt)
    vehicles: list[dict[str, Any]] = []
    for i in range(v.shape[1]):
        row: dict[str, Any] = {
            "id": i,
            "speed_error_l2": float(l2[i]),
            "speed_error_peak": float(np.max(np.abs(e[:, i]))),
        }
        if i > 0:
            desired = standstill[i - 1] + headway[i - 1] * v[-1, i]
            row["final_spacing_error"] = float(s[-1, i] - desired)
            row["min_spacing"] = float(np.nanmin(s[:, i]))
        vehicles.append(row)
    ratios = [
        {"id": i, "ratio": float(l2[i] / l2[i - 1])}
        for i in range(1, v.shape[1])
        if l2[i - 1] > 1e-9
    ]
    return {"vehicles": vehicles, "string_ratios": ratios}


def accel_ratios(t: np.ndarray, a: np.ndarray) -> list[dict[str, Any]]:
    """||a_i||_2 / ||a_{i-1}||_2: the amplification G_i bounds even for a step in speed, where
    the speed errors are not square-integrable. Only where the predecessor moved at all."""
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    l2 = np.sqrt(np.sum(a * a, axis=0) * dt)
    return [{"id": i, "ratio": float(l2[i] / l2[i - 1])}
            for i in range(1, a.shape[1]) if l2[i - 1] > 1e-9]


def result_metrics(r: SimResult) -> dict[str, Any]:
    fs = r.scenario.followers
    m = platoon_metrics(r.t, r.v, r.s, [f.config.gains.standstill for f in fs],
                        [f.config.gains.headway for f in fs])
    return {
        "scenario": r.scenario.name,
        "controller": r.controller,
        "duration": r.scenario.duration,
        **m,
        "accel_ratios": accel_ratios(r.t, r.a),
        "limited_ticks": {str(i + 1): n for i, n in enumerate(r.limited_ticks)},
    }
