"""The scenario's scripted driver: presses engage for ``ENGAGE_PRESS`` at the engage tick
and holds the brake pedal from the brake tick on; nothing before the scenario runs."""

from __future__ import annotations

from cacc.contract import DriverHmi
from cacc.scenario import ENGAGE_PRESS, Scenario

EPS = 1e-9  # s: an instant computed from ticks counts as the tick's


class ScriptedDriver:
    def __init__(self, sc: Scenario) -> None:
        self.engage_t = sc.engage_tick * sc.ts
        self.brake_t = None if sc.brake_tick is None else sc.brake_tick * sc.ts

    def brakes(self, t: float, running: bool) -> bool:
        return running and self.brake_t is not None and t >= self.brake_t - EPS

    def hmi(self, t: float, running: bool) -> DriverHmi:
        """The driver's HMI frame at scenario time ``t``."""
        if not running:
            return DriverHmi(False, False, False, 0.0)
        pressing = self.engage_t - EPS <= t < self.engage_t + ENGAGE_PRESS - EPS
        return DriverHmi(pressing, False, self.brakes(t, running), 0.0)

    def events(self, t_start: float | None) -> list[float]:
        """Clock times at which the driver changes the drive-by-wire's input (the scenario
        started at clock time ``t_start``)."""
        if t_start is None or self.brake_t is None:
            return []
        return [t_start + self.brake_t]
