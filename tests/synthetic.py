"""A small synthetic validation project: step-steer runs of a known second-order vehicle and a
Python model of the same (or a deliberately wrong) vehicle. Used by pipeline, plugin and CLI tests.

Yaw rate r(s)/delta_sw(s) = K wn^2 / (s^2 + 2 zeta wn s + wn^2); ay = vx * r.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
from scipy import signal

TRUE = {"K": 0.30, "wn": 9.0, "zeta": 0.55}  # gain 1/s, rad/s, -

MODEL_PY = '''
import numpy as np
from scipy import signal


def simulate(t, inputs, parameters):
    """Second-order yaw response to the hand-wheel angle; ay = vx * r."""
    K, wn, zeta = parameters["K"], parameters["wn"], parameters["zeta"]
    system = signal.lti([K * wn**2], [1.0, 2 * zeta * wn, wn**2])
    _, r, _ = signal.lsim(system, inputs["swa"], t)
    return {"r": r, "ay": inputs["vx"] * r}
'''


def response(t: np.ndarray, swa: np.ndarray, K: float, wn: float, zeta: float) -> np.ndarray:
    system = signal.lti([K * wn**2], [1.0, 2 * zeta * wn, wn**2])
    _, r, _ = signal.lsim(system, swa, t)
    return r


def write_runs(folder: Path, n_runs: int = 5, seed: int = 7, duration: float = 8.0) -> list[Path]:
    """Runs with the step at a random time, final angle 40 +- 3 deg, speed 70 +- 2 km/h, noise."""
    rng = np.random.default_rng(seed)
    folder.mkdir(parents=True, exist_ok=True)
    t = np.round(np.arange(0.0, duration, 0.01), 10)
    paths = []
    for i in range(n_runs):
        t_step = 2.0 + rng.uniform(0.0, 0.5)
        final = np.deg2rad(40.0 + rng.uniform(-3, 3))
        ramp = 0.1 + rng.uniform(0, 0.05)
        swa = final * np.clip((t - t_step) / ramp, 0.0, 1.0)
        vx = (70.0 + rng.uniform(-2, 2)) / 3.6
        r = response(t, swa, **TRUE) * (1 + rng.normal(0, 0.02))
        rows = np.column_stack([
            t,
            np.rad2deg(swa) + rng.normal(0, 0.1, t.size),
            np.rad2deg(r) + rng.normal(0, 0.1, t.size),
            vx * r + rng.normal(0, 0.03, t.size),
            np.full(t.size, vx * 3.6) + rng.normal(0, 0.05, t.size),
        ])
        path = folder / f"run{i + 1:02d}.csv"
        np.savetxt(path, rows, delimiter=",", header="t,SWA,YawRate,Ay,vx", comments="", fmt="%.5f")
        paths.append(path)
    return paths


def spec_text(model_params: dict | None = None, extra_requirements: str = "", criteria: str | None = None) -> str:
    p = {**TRUE, **(model_params or {})}
    if criteria is None:
        criteria = """\
          - id: C-GAIN
            verifies: [REQ-1]
            metric: steady_state_gain
            signals: [yaw_rate, lateral_acceleration]
            allowance: 5 %
          - id: C-PEAK-TIME
            verifies: [REQ-2]
            metric: peak_time
            signals: [yaw_rate]
            allowance: {average_of_metrics: 0.05 s, metrics_of_average: 0.1 s}
          - id: C-EDZ
            verifies: [REQ-2]
            metric: edz
            signals: [yaw_rate]
            exclude: [-0.1 s, 0.8 s]
            allowance: 5 %
        """
    template = textwrap.dedent("""\
        vdspec: 1
        project:
          name: Synthetic car
          purpose: Test the test framework.
          confidence: 0.95
        real_events:
          - id: RE-1
            title: Lane change
        requirements:
          - id: REQ-1
            title: Gains
            text: Gains within the interval plus 5 %.
            derived_from: [RE-1]
          - id: REQ-2
            title: Transient
            text: Peak time within the interval plus 0.05 s.
            derived_from: [RE-1]
        @EXTRA@
        model:
          python: model.py:simulate
          inputs: {steering_wheel_angle: swa, speed: vx}
          outputs: {yaw_rate: r, lateral_acceleration: ay}
          parameters: {K: @K@, wn: @WN@, zeta: @ZETA@}
        maneuvers:
          - id: STEP
            type: iso7401-step
            title: Step steer
            runs: runs/run*.csv
            channels:
              time: {column: t, unit: s}
              steering_wheel_angle: {column: SWA, unit: deg}
              yaw_rate: {column: YawRate, unit: deg/s}
              lateral_acceleration: {column: Ay, unit: m/s^2}
              speed: {column: vx, unit: km/h}
            criteria:
        @CRITERIA@
        """)
    return (template
            .replace("@EXTRA@\n", textwrap.indent(textwrap.dedent(extra_requirements), "  "))
            .replace("@K@", repr(p["K"])).replace("@WN@", repr(p["wn"])).replace("@ZETA@", repr(p["zeta"]))
            .replace("@CRITERIA@\n", textwrap.indent(textwrap.dedent(criteria), "      ")))


def make_project(folder: Path, n_runs: int = 5, **spec_kw) -> Path:
    """Write runs, model.py and spec.yaml into folder; returns the spec path."""
    folder.mkdir(parents=True, exist_ok=True)
    write_runs(folder / "runs", n_runs)
    (folder / "model.py").write_text(MODEL_PY)
    spec = folder / "spec.yaml"
    spec.write_text(spec_text(**spec_kw))
    return spec
