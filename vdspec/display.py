"""How signals are shown to people: SI unit inside, engineers' unit in tables and plots."""

from __future__ import annotations

import math

_DEG = 180.0 / math.pi

# signal -> (SI unit, display unit, display = SI * scale)
SIGNAL_UNITS: dict[str, tuple[str, str, float]] = {
    "time": ("s", "s", 1.0),
    "steering_wheel_angle": ("rad", "deg", _DEG),
    "road_wheel_angle": ("rad", "deg", _DEG),
    "side_slip_angle": ("rad", "deg", _DEG),
    "yaw_rate": ("rad/s", "deg/s", _DEG),
    "lateral_acceleration": ("m/s^2", "m/s^2", 1.0),
    "longitudinal_acceleration": ("m/s^2", "m/s^2", 1.0),
    "speed": ("m/s", "km/h", 3.6),
    "lateral_velocity": ("m/s", "m/s", 1.0),
}


def display_unit(signal: str) -> tuple[str, str, float]:
    """(SI unit, display unit, scale) of a vdspec signal; unknown signals are shown in SI."""
    return SIGNAL_UNITS.get(signal, ("", "", 1.0))
