"""Deliberately broken model functions (test helpers for tests/test_python_model.py)."""

import numpy as np


def simulate(t, inputs, parameters):
    scale = 0.0
    return {"r": inputs["swa"] / 1.0, "ay": 1.0 / scale}  # CRASH-LINE


def numpy_error(t, inputs, parameters):
    return {"r": np.reshape(t, (7, -1, 3))}  # NUMPY-LINE


def _helper(x):
    return x["missing"]  # HELPER-LINE


def nested(t, inputs, parameters):
    return _helper(inputs)  # NESTED-LINE
