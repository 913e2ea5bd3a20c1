"""A synthetic double-lane-change project: runs of two one-period sine waves of the
steering-wheel angle (the first turning negative, the second positive) with a steady entry, a
steady middle and a steady exit, through a known yaw model, and a Python model of the same (or a
deliberately wrong) vehicle. Used by tests/test_lane_change_pipeline.py.

Yaw rate r = K * u(t - delay) (steering-wheel angle u in rad, K in 1/s), ay = vx * r; the
measured outputs carry white noise. With a pure delay the truth of every metric is known: the
lags are the delay, the output's extrema are the steering's extrema shifted by it, scaled by K.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
from synthetic_project import fill, write_project

TRUE = {"K": 0.2, "delay": 0.12, "gain": 1.0, "delay2": 0.12, "t_switch": 1.0e9}
# s: in every run of write_runs() after the response to wave 1 (the wave ends by 4.62 s, its
# response by 4.74 s) and before that to wave 2 (from 4.99 s + delay)
SWITCH = 4.90
VX = 16.7  # m/s (60 km/h)
DT = 0.01

MODEL_PY = '''
import numpy as np


def simulate(t, inputs, parameters):
    K = parameters["K"] * parameters["gain"]
    swa = inputs["swa"]
    u = np.interp(t - parameters["delay"], t, swa, left=swa[0])
    # optional: another delay from t_switch on (in the steady middle of every run)
    u2 = np.interp(t - parameters["delay2"], t, swa, left=swa[0])
    u = np.where(t < parameters["t_switch"], u, u2)
    r = K * u
    return {"r": r, "ay": inputs["vx"] * r}
'''


def steering(t: np.ndarray, t1: float, f1: float, a1: float, middle: float, f2: float,
             a2: float) -> tuple[np.ndarray, dict]:
    """Entry straight, wave 1 (one period of -a1 sin), a steady middle, wave 2 (one period of
    +a2 sin), exit straight. Returns u and the true extremum times/values of u."""
    u = np.zeros_like(t)
    T1, T2 = 1.0 / f1, 1.0 / f2
    t2 = t1 + T1 + middle
    w1 = (t >= t1) & (t < t1 + T1)
    w2 = (t >= t2) & (t < t2 + T2)
    u[w1] = -a1 * np.sin(2 * np.pi * f1 * (t[w1] - t1))
    u[w2] = a2 * np.sin(2 * np.pi * f2 * (t[w2] - t2))
    truth = {"t1": t1, "t2": t2,
             "extrema_t": (t1 + T1 / 4, t1 + 3 * T1 / 4, t2 + T2 / 4, t2 + 3 * T2 / 4),
             "extrema_value": (-a1, a1, a2, -a2)}
    return u, truth


def draw(rng: np.random.Generator) -> dict:
    return {"t1": rng.uniform(2.0, 2.6), "f1": 0.5 * rng.uniform(0.97, 1.03),
            "a1": np.deg2rad(60.0) * rng.uniform(0.95, 1.05), "middle": rng.uniform(0.8, 1.3),
            "f2": 0.55 * rng.uniform(0.97, 1.03), "a2": np.deg2rad(70.0) * rng.uniform(0.95, 1.05)}


def write_runs(folder: Path, n_runs: int = 6, seed: int = 3888, duration: float = 12.0,
               noise: float = 0.005, middle_extra: float = 0.0) -> list[dict]:
    """Runs with the true model's outputs plus white noise (std ``noise`` of the yaw rate's
    amplitude); returns the drawn conditions and truths per run. ``middle_extra`` (s) lengthens
    every middle portion, i.e. moves the second wave later (the same draws otherwise)."""
    rng = np.random.default_rng(seed)
    folder.mkdir(parents=True, exist_ok=True)
    t = np.round(np.arange(0.0, duration + DT / 2, DT), 10)
    out = []
    for i in range(n_runs):
        cond = draw(rng)
        cond["middle"] += middle_extra
        u, truth = steering(t, **cond)
        r = TRUE["K"] * np.interp(t - TRUE["delay"], t, u, left=0.0)
        amp = TRUE["K"] * max(cond["a1"], cond["a2"])
        rows = np.column_stack([t, np.rad2deg(u) + rng.normal(0, 0.05, t.size),
                                r + rng.normal(0, noise * amp, t.size),
                                VX * r + rng.normal(0, noise * VX * amp, t.size), np.full(t.size, VX)])
        np.savetxt(folder / f"run{i + 1:02d}.csv", rows, delimiter=",", header="t,swa,r,ay,vx",
                   comments="", fmt="%.8g")
        out.append({**cond, **truth})
    return out


CRITERIA = """\
  - id: C-LAG
    verifies: [REQ-1]
    metric: half_lag
    signals: [yaw_rate, lateral_acceleration]
    allowance: 0.05 s
  - id: C-TIME
    verifies: [REQ-1]
    metric: extremum_time
    signals: [yaw_rate]
    allowance: {average_of_metrics: 0.05 s, metrics_of_average: 0.1 s}
  - id: C-VALUE
    verifies: [REQ-2]
    metric: extremum_value
    signals: [yaw_rate, lateral_acceleration]
    allowance: 5 %
"""


def spec_text(model_params: dict | None = None, criteria: str | None = None,
              analysis: str = "") -> str:
    p = {**TRUE, **(model_params or {})}
    text = textwrap.dedent("""\
        vdspec: 1
        project: {name: Synthetic lane change, purpose: Test the double-lane-change pipeline., confidence: 0.95}
        real_events:
          - {id: RE-1, title: Emergency lane change}
        requirements:
          - {id: REQ-1, title: Timing, derived_from: [RE-1]}
          - {id: REQ-2, title: Magnitudes, derived_from: [RE-1]}
        model:
          python: model.py:simulate
          inputs: {steering_wheel_angle: swa, speed: vx}
          outputs: {yaw_rate: r, lateral_acceleration: ay}
          parameters: @PARAMS@
        maneuvers:
          - id: DLC
            type: iso3888-1-double-lane-change
            runs: runs/run*.csv
            channels:
              time: {column: t, unit: s}
              steering_wheel_angle: {column: swa, unit: deg}
              yaw_rate: {column: r, unit: rad/s}
              lateral_acceleration: {column: ay, unit: m/s^2}
              speed: {column: vx, unit: m/s}
        @ANALYSIS@
            criteria:
        @CRITERIA@
        """)
    return fill(text, p, criteria or CRITERIA, analysis)


def make_project(folder: Path, runs_from: Path | None = None, **spec_kw) -> Path:
    return write_project(folder, MODEL_PY, spec_text(**spec_kw), write_runs, runs_from)
