"""Fixture model for the spec loader tests (never run by them)."""


def simulate(t, inputs, parameters):
    return {"yaw_rate": 0.0 * t, "lateral_acceleration": 0.0 * t}
