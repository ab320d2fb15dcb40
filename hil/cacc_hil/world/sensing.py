"""What each follower's sensors measure of the platoon and send in a publication slot: the
radar's spacing and closing speed to its predecessor, the wheel speed, the IMU's
acceleration; each through the sensor model (noise, bias, resolution), each frame on its
own cycle (a multiple of the slot, ``Grid.every``)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator

import numpy as np

from cacc.contract import ImuAccel, RadarTarget, WheelSpeed
from cacc.objects import RadarObject
from cacc.scenario import SensorModel

SPACING, SPEED, ACCEL = 0, 1, 2  # the sensor model's quantities


class Sensors:
    """What a sensor reports of a true value: noise (seeded, the world's one generator, so a
    run's draws never shift), then bias, then the sensor's resolution."""

    def __init__(self, model: SensorModel, rng: np.random.Generator) -> None:
        self.model, self.rng = model, rng

    def __call__(self, value: float, which: int) -> float:
        s = self.model
        if s.noise[which]:
            value += s.noise[which] * float(self.rng.standard_normal())
        value += s.bias[which]
        if s.quantum[which]:
            value = round(value / s.quantum[which]) * s.quantum[which]
        return value


# the radar's true target: (found, bumper-to-bumper gap m, its speed minus ours m/s, its ID)
Target = tuple[bool, float, float, int]


def sensor_frames(n: int, every: dict[str, int], state: np.ndarray, i: int,
                  target: Callable[[], Target], sense: Sensors,
                  wheel_radius: float, objects: Callable[[], list[RadarObject]] | None = None,
                  objects_every: int = 1) -> Iterator[tuple[str, object]]:
    """Vehicle i's sensor frames due in slot n, from the plant's ``state`` (rows: vehicles;
    columns: x, v, a) and the radar's true target (asked for only when its frame is due:
    the radar's selection counts its cycles). With ``objects``, the radar is an object
    radar: every ``objects_every`` slots its whole list (``RADAR_OBJECTS``), each object's
    distance and speed through the sensor model, in place of the single target."""
    if objects is not None:
        if n % objects_every == 0:
            yield "RADAR_OBJECTS", [dataclasses.replace(
                o, long_dist=sense(o.long_dist, SPACING), rel_speed=sense(o.rel_speed, SPEED))
                for o in objects()]
    elif n % every["RADAR_TARGET"] == 0:
        found, gap, rel_speed, target_id = target()
        spacing, rel = sense(gap, SPACING), sense(rel_speed, SPEED)
        yield "RADAR_TARGET", (RadarTarget(True, spacing, rel, target_id) if found
                               else RadarTarget(False, 0.0, 0.0, 0))
    if n % every["WHEEL_SPEED"] == 0:
        yield "WHEEL_SPEED", WheelSpeed(sense(state[i, 1], SPEED) / wheel_radius)
    if n % every["IMU_ACCEL"] == 0:
        yield "IMU_ACCEL", ImuAccel(sense(state[i, 2], ACCEL))
