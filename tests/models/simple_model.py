"""Small Python models for tests/test_python_model.py."""

import numpy as np

IMPORTS = 0
IMPORTS += 1  # counts how often the module is executed (vdspec loads it once)
CALLS = []


def simulate(t, inputs, parameters):
    """A static 'model': r = gain * swa, ay = vx * r; records what it was given."""
    CALLS.append({"t": t, "inputs": inputs, "parameters": parameters})
    gain = parameters.get("gain", 1.0)
    r = gain * inputs["swa"]
    return {"r": r, "ay": inputs["vx"] * r, "extra": np.zeros_like(t)}


def missing_key(t, inputs, parameters):
    return {"yawrate": np.zeros_like(t), "ay": np.zeros_like(t)}


def wrong_length(t, inputs, parameters):
    return {"r": np.zeros(len(t) - 1), "ay": np.zeros_like(t)}


def returns_nan(t, inputs, parameters):
    r = np.zeros_like(t)
    r[len(t) // 2] = np.nan
    return {"r": r, "ay": np.zeros_like(t)}


def returns_inf(t, inputs, parameters):
    ay = np.zeros_like(t)
    ay[3] = np.inf
    return {"r": np.zeros_like(t), "ay": ay}


def returns_list(t, inputs, parameters):
    return [np.zeros_like(t), np.zeros_like(t)]


def returns_text(t, inputs, parameters):
    return {"r": ["a"] * len(t), "ay": np.zeros_like(t)}


def two_arguments(t, inputs):
    return {}


not_a_function = 3
