"""Units a vehicle's DBC may give a mapped signal in, and their factor to the controller's SI.

Each quantity the controller reads or writes has one SI unit (m, m/s, m/s^2, %); a DBC
signal's unit, as its ``unit`` string says or as the profile overrides it, converts to it by
one factor. A wheel's rotational speed (rad/s, rpm) needs the wheel radius, which comes from
the vehicle config at binding time.
"""

from __future__ import annotations

import math

G = 9.80665  # m/s^2 per g, standard gravity (ISO 80000-3)
WHEEL = "wheel"  # marks a factor to be multiplied by the wheel radius (m)

# quantity -> {unit as written (lower case, spaces removed) -> SI factor or (factor, WHEEL)}
UNITS: dict[str, dict[str, float | tuple[float, str]]] = {
    "distance": {"m": 1.0, "cm": 0.01, "mm": 0.001, "ft": 0.3048},
    "speed": {"m/s": 1.0, "mps": 1.0, "km/h": 1 / 3.6, "kph": 1 / 3.6, "kmh": 1 / 3.6,
              "kmph": 1 / 3.6, "mph": 0.44704, "rad/s": (1.0, WHEEL),
              "rpm": (2 * math.pi / 60, WHEEL), "1/min": (2 * math.pi / 60, WHEEL)},
    "accel": {"m/s^2": 1.0, "m/s2": 1.0, "m/s²": 1.0, "mps2": 1.0, "g": G},
    "percent": {"%": 1.0, "pct": 1.0, "percent": 1.0, "ratio": 100.0},
    "yaw_rate": {"rad/s": 1.0, "deg/s": math.pi / 180, "°/s": math.pi / 180,
                 "degps": math.pi / 180},
}
SI = {"distance": "m", "speed": "m/s", "accel": "m/s^2", "percent": "%", "yaw_rate": "rad/s"}


def normalise(unit: str) -> str:
    return unit.strip().lower().replace(" ", "")


def known(quantity: str, unit: str) -> bool:
    return normalise(unit) in UNITS[quantity]


def factor(quantity: str, unit: str, wheel_radius: float) -> float:
    """SI per DBC unit of ``quantity``; KeyError for a unit it cannot be converted from."""
    f = UNITS[quantity][normalise(unit)]
    if isinstance(f, tuple):
        return f[0] * wheel_radius
    return f


def unit_problem(quantity: str, unit: str | None) -> str | None:
    """Why ``unit`` cannot be converted to ``quantity``'s SI unit, or None if it can."""
    if unit is None:
        return (f"the DBC gives the signal no unit: say unit: (one of "
                f"{', '.join(u for u in UNITS[quantity] if u)})")
    if known(quantity, unit):
        return None
    return (f"unit {unit!r} does not convert to {SI[quantity]} (known: "
            f"{', '.join(repr(u) for u in UNITS[quantity])})")
