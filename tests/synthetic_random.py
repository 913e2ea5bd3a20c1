"""A synthetic random-steer project: long runs of band-limited random road-wheel steering through
a known second-order yaw model, and a Python model of the same (or a deliberately wrong)
vehicle. Used by tests/test_random_steer.py.

Yaw rate r(s)/delta(s) = K wn^2 / (s^2 + 2 zeta wn s + wn^2) e^(-s delay); ay = vx * r.
The input is the road-wheel angle (`analysis.input: road_wheel_angle`).
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
from scipy import signal
from synthetic_project import fill, write_project

TRUE = {"K": 5.0, "wn": 9.0, "zeta": 0.6, "delay": 0.0, "gain": 1.0}

MODEL_PY = '''
import numpy as np
from scipy import signal


def simulate(t, inputs, parameters):
    K, wn, zeta = parameters["K"] * parameters["gain"], parameters["wn"], parameters["zeta"]
    delta = np.interp(t - parameters["delay"], t, inputs["delta"], left=0.0)
    _, r, _ = signal.lsim(signal.lti([K * wn**2], [1.0, 2 * zeta * wn, wn**2]), delta, t)
    return {"r": r, "ay": inputs["vx"] * r}
'''


def write_runs(folder: Path, n_runs: int = 4, seed: int = 5, duration: float = 120.0) -> list[Path]:
    """White noise through a 2 Hz Butterworth low-pass, 1.5 deg rms road-wheel angle, 25 m/s,
    1 % output noise."""
    rng = np.random.default_rng(seed)
    folder.mkdir(parents=True, exist_ok=True)
    t = np.round(np.arange(0.0, duration, 0.01), 10)
    b, a = signal.butter(2, 2.0, fs=100.0)
    system = signal.lti([TRUE["K"] * TRUE["wn"] ** 2], [1.0, 2 * TRUE["zeta"] * TRUE["wn"], TRUE["wn"] ** 2])
    paths = []
    for i in range(n_runs):
        u = signal.lfilter(b, a, rng.normal(0, 1, t.size))
        u *= np.deg2rad(1.5) / np.std(u)
        _, r, _ = signal.lsim(system, u, t)
        vx = 25.0
        rms = float(np.std(r))
        rows = np.column_stack([t, u, r + rng.normal(0, 0.01 * rms, t.size),
                                vx * r + rng.normal(0, 0.01 * vx * rms, t.size), np.full(t.size, vx)])
        path = folder / f"run{i + 1:02d}.csv"
        np.savetxt(path, rows, delimiter=",", header="t,delta,r,ay,vx", comments="", fmt="%.8g")
        paths.append(path)
    return paths


CRITERIA = """\
  - id: C-GAIN
    verifies: [REQ-1]
    metric: gain
    signals: [yaw_rate, lateral_acceleration]
    allowance: 10 % at 1 Hz
  - id: C-PHASE
    verifies: [REQ-1]
    metric: phase
    signals: [yaw_rate]
    allowance: 15 deg
  - id: C-SSG
    verifies: [REQ-1]
    metric: steady_state_gain
    signals: [yaw_rate]
    allowance: 5 %
  - id: C-LAG
    verifies: [REQ-2]
    metric: time_lag
    signals: [yaw_rate, lateral_acceleration]
    compare: [average_of_metrics]
    allowance: 0.02 s
"""


def spec_text(model_params: dict | None = None, criteria: str | None = None,
              analysis: str | None = None) -> str:
    p = {**TRUE, **(model_params or {})}
    analysis = analysis if analysis is not None else (
        "analysis: {input: road_wheel_angle, f_range: [0.1 Hz, 2 Hz], segment: 10.24 s}\n")
    text = textwrap.dedent("""\
        vdspec: 1
        project: {name: Synthetic random steer, purpose: Test the random-steer pipeline., confidence: 0.95}
        real_events:
          - {id: RE-1, title: Free driving}
        requirements:
          - {id: REQ-1, title: Frequency response, derived_from: [RE-1]}
          - {id: REQ-2, title: Lag, derived_from: [RE-1]}
        model:
          python: model.py:simulate
          inputs: {road_wheel_angle: delta, speed: vx}
          outputs: {yaw_rate: r, lateral_acceleration: ay}
          parameters: @PARAMS@
        maneuvers:
          - id: RANDOM
            type: iso7401-random-steer
            runs: runs/run*.csv
            channels:
              time: {column: t, unit: s}
              road_wheel_angle: {column: delta, unit: rad}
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
