"""A synthetic sine-sweep project: noisy sweeps of a known second-order vehicle and a Python
model of the same (or a deliberately wrong) vehicle. Used by sweep pipeline, plugin and report
tests.

Yaw rate r(s)/delta_sw(s) = K wn^2 / (s^2 + 2 zeta wn s + wn^2) e^(-s delay); ay = vx * r.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
from scipy import signal
from synthetic_project import write_project

TRUE = {"K": 0.30, "wn": 9.0, "zeta": 0.55, "delay": 0.0}  # 1/s, rad/s, -, s

MODEL_PY = '''
import numpy as np
from scipy import signal


def simulate(t, inputs, parameters):
    """Second-order yaw response to the (optionally delayed) hand-wheel angle; ay = vx * r."""
    K, wn, zeta = parameters["K"], parameters["wn"], parameters["zeta"]
    swa = np.interp(t - parameters["delay"], t, inputs["swa"], left=0.0)
    system = signal.lti([K * wn**2], [1.0, 2 * zeta * wn, wn**2])
    _, r, _ = signal.lsim(system, swa, t)
    return {"r": r, "ay": inputs["vx"] * r}
'''


def gain(f, K=TRUE["K"], wn=TRUE["wn"], zeta=TRUE["zeta"]):
    """|r / delta_sw| of the true vehicle at f (Hz)."""
    s = 2j * np.pi * np.asarray(f, float)
    return np.abs(K * wn**2 / (s**2 + 2 * zeta * wn * s + wn**2))


def sweep(t: np.ndarray, t0: float, duration: float, f0: float, f1: float, amplitude: float) -> np.ndarray:
    """Log sine sweep f0 -> f1 from t0, ended at its last zero crossing (rad)."""
    tau = np.clip(t - t0, 0.0, duration)
    k = f1 / f0
    phase = 2 * np.pi * f0 * duration / np.log(k) * (k ** (tau / duration) - 1.0)
    u = amplitude * np.sin(phase)
    u[(t < t0) | (t > t0 + duration)] = 0.0
    active = np.flatnonzero((t >= t0) & (t <= t0 + duration))
    signs = np.sign(u[active])
    change = np.flatnonzero(signs[:-1] * signs[1:] < 0)
    u[active[change[-1] + 1]:] = 0.0
    return u


def write_runs(folder: Path, n_runs: int = 6, seed: int = 11, duration: float = 24.0,
               durations: list[float] | None = None) -> list[Path]:
    """Sweeps 0.2 -> 2.5 Hz of 20 deg +- 2 deg at 80 +- 1 km/h after 3 s straight ahead,
    0.1 deg steering noise and 1 % output noise; `durations` gives each run its own sweep length
    (the record stays `duration` + 6 s long)."""
    rng = np.random.default_rng(seed)
    folder.mkdir(parents=True, exist_ok=True)
    t = np.round(np.arange(0.0, duration + 6.0, 0.01), 10)
    paths = []
    for i in range(n_runs):
        length = durations[i] if durations is not None else duration
        swa = sweep(t, 3.0 + rng.uniform(0, 0.3), length, 0.2, 2.5, np.deg2rad(20 + rng.uniform(-2, 2)))
        vx = (80.0 + rng.uniform(-1, 1)) / 3.6
        system = signal.lti([TRUE["K"] * TRUE["wn"] ** 2], [1.0, 2 * TRUE["zeta"] * TRUE["wn"], TRUE["wn"] ** 2])
        _, r, _ = signal.lsim(system, swa, t)
        rms = float(np.sqrt(np.mean(r ** 2)))
        rows = np.column_stack([
            t,
            np.rad2deg(swa) + rng.normal(0, 0.1, t.size),
            np.rad2deg(r + rng.normal(0, 0.01 * rms, t.size)),
            vx * r + rng.normal(0, 0.01 * vx * rms, t.size),
            np.full(t.size, vx * 3.6) + rng.normal(0, 0.05, t.size),
        ])
        path = folder / f"run{i + 1:02d}.csv"
        np.savetxt(path, rows, delimiter=",", header="t,SWA,YawRate,Ay,vx", comments="", fmt="%.6f")
        paths.append(path)
    return paths


CRITERIA = """\
  - id: C-GAIN
    verifies: [REQ-1]
    metric: gain
    signals: [yaw_rate, lateral_acceleration]
    allowance: 10 % at 1 Hz
  - id: C-PHASE
    verifies: [REQ-2]
    metric: phase
    signals: [yaw_rate]
    allowance: 15 deg
  - id: C-SSG
    verifies: [REQ-1]
    metric: steady_state_gain
    signals: [yaw_rate]
    allowance: 10 %
  - id: C-PHI1
    verifies: [REQ-2]
    metric: phase_at
    signals: [yaw_rate]
    allowance: 5 deg
"""


def spec_text(model_params: dict | None = None, criteria: str | None = None, analysis: str = "") -> str:
    p = {**TRUE, **(model_params or {})}
    template = textwrap.dedent("""\
        vdspec: 1
        project:
          name: Synthetic car, frequency response
          purpose: Test the sine-sweep pipeline.
          confidence: 0.95
        real_events:
          - id: RE-1
            title: Steering at speed
        requirements:
          - id: REQ-1
            title: Gain
            text: Gain within the interval plus 10 % of the gain at 1 Hz.
            derived_from: [RE-1]
          - id: REQ-2
            title: Phase
            text: Phase within the interval plus 15 deg.
            derived_from: [RE-1]
        model:
          python: model.py:simulate
          inputs: {steering_wheel_angle: swa, speed: vx}
          outputs: {yaw_rate: r, lateral_acceleration: ay}
          parameters: {K: @K@, wn: @WN@, zeta: @ZETA@, delay: @DELAY@}
        maneuvers:
          - id: SWEEP
            type: iso7401-sine-sweep
            title: Sine sweep 80 km/h
            runs: runs/run*.csv
            channels:
              time: {column: t, unit: s}
              steering_wheel_angle: {column: SWA, unit: deg}
              yaw_rate: {column: YawRate, unit: deg/s}
              lateral_acceleration: {column: Ay, unit: m/s^2}
              speed: {column: vx, unit: km/h}
        @ANALYSIS@
            criteria:
        @CRITERIA@
        """)
    return (template
            .replace("@K@", repr(p["K"])).replace("@WN@", repr(p["wn"]))
            .replace("@ZETA@", repr(p["zeta"])).replace("@DELAY@", repr(p["delay"]))
            .replace("@ANALYSIS@\n", textwrap.indent(textwrap.dedent(analysis), "    "))
            .replace("@CRITERIA@\n", textwrap.indent(textwrap.dedent(criteria or CRITERIA), "      ")))


def make_project(folder: Path, n_runs: int = 6, runs_from: Path | None = None, **spec_kw) -> Path:
    """Write runs (or copy them from `runs_from`), model.py and spec.yaml; returns the spec path."""
    return write_project(folder, MODEL_PY, spec_text(**spec_kw), lambda d: write_runs(d, n_runs),
                         runs_from)
