"""Figures of merit of a platoon run, shared by the simulator and the HIL bench report."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .records import Schema
from .sim import SimResult


@dataclass(frozen=True)
class VehicleMetrics:
    """One vehicle's speed error against the leader's final speed; a follower's spacing."""
    id: int
    speed_error_l2: float
    speed_error_peak: float
    final_spacing_error: float | None = None  # m, against the spacing policy (followers)
    min_spacing: float | None = None  # m (followers)


@dataclass(frozen=True)
class Ratio:
    """A follower's ||.||_2 against its predecessor's."""
    id: int
    ratio: float


@dataclass(frozen=True)
class RunMetrics:
    """A run's figures of merit: metrics.json of ``cacc simulate``, and the bench report's."""
    SCHEMA: ClassVar[Schema] = Schema("metrics", 1)
    scenario: str
    controller: str
    duration: float
    vehicles: list[VehicleMetrics]
    string_ratios: list[Ratio]  # ||e_i||_2 / ||e_i-1||_2
    accel_ratios: list[Ratio]  # ||a_i||_2 / ||a_i-1||_2
    limited_ticks: dict[str, int]  # follower id -> ticks where the envelope bound


def speed_errors(v: np.ndarray) -> np.ndarray:
    """v_i - v_0(end): each vehicle's error against the leader's final speed, (K, N+1)."""
    return v - v[-1, 0]


def platoon_metrics(t: np.ndarray, v: np.ndarray, s: np.ndarray, standstill: list[float],
                    headway: list[float]) -> tuple[list[VehicleMetrics], list[Ratio]]:
    """Per vehicle id: speed_error_l2, speed_error_peak, final_spacing_error; and the
    string ratios ||e_i||_2 / ||e_{i-1}||_2 wherever the predecessor's error is not zero."""
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    e = speed_errors(v)
    l2 = np.sqrt(np.sum(e * e, axis=0) * dt)
    vehicles = []
    for i in range(v.shape[1]):
        spacing: tuple[float | None, float | None] = (None, None)
        if i > 0:
            desired = standstill[i - 1] + headway[i - 1] * v[-1, i]
            spacing = float(s[-1, i] - desired), float(np.nanmin(s[:, i]))
        vehicles.append(VehicleMetrics(i, float(l2[i]), float(np.max(np.abs(e[:, i]))),
                                       *spacing))
    ratios = [Ratio(i, float(l2[i] / l2[i - 1])) for i in range(1, v.shape[1])
              if l2[i - 1] > 1e-9]
    return vehicles, ratios


def accel_ratios(t: np.ndarray, a: np.ndarray) -> list[Ratio]:
    """||a_i||_2 / ||a_{i-1}||_2: the amplification G_i bounds even for a step in speed, where
    the speed errors are not square-integrable. Only where the predecessor moved at all."""
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    l2 = np.sqrt(np.sum(a * a, axis=0) * dt)
    return [Ratio(i, float(l2[i] / l2[i - 1])) for i in range(1, a.shape[1])
            if l2[i - 1] > 1e-9]


def result_metrics(r: SimResult) -> RunMetrics:
    fs = r.scenario.followers
    vehicles, ratios = platoon_metrics(r.t, r.v, r.s, [f.config.gains.standstill for f in fs],
                                       [f.config.gains.headway for f in fs])
    return RunMetrics(r.scenario.name, r.controller, r.scenario.duration, vehicles, ratios,
                      accel_ratios(r.t, r.a),
                      {str(i + 1): n for i, n in enumerate(r.limited_ticks)})
