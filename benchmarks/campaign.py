"""A synthetic validation campaign for the executor benchmarks: N step-steer runs of `duration`
seconds at 100 Hz (the step at 2.4-2.6 s, 40 +- 3 deg, 70 +- 2 km/h, sensor noise), and a spec
that drives the bundled single-track FMU (built from models/single_track) through them with the
example's step criteria.

    from campaign import make_campaign
    spec_path = make_campaign(folder, runs=200, duration=30.0)
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
from scipy import signal

ROOT = Path(__file__).resolve().parents[1]


def _yaw_rate(t: np.ndarray, swa: np.ndarray) -> np.ndarray:
    """A second-order yaw response (gain 0.3 1/s per rad of hand-wheel angle)."""
    wn, zeta, gain = 9.0, 0.55, 0.3
    _, r, _ = signal.lsim(signal.lti([gain * wn**2], [1.0, 2 * zeta * wn, wn**2]), swa, t)
    return r


def write_runs(folder: Path, runs: int, duration: float, seed: int = 1) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    t = np.round(np.arange(0.0, duration, 0.01), 10)
    for i in range(runs):
        t_step = 2.4 + rng.uniform(0.0, 0.2)
        final = np.deg2rad(40.0 + rng.uniform(-3, 3))
        swa = final * np.clip((t - t_step) / (0.1 + rng.uniform(0, 0.05)), 0.0, 1.0)
        vx = (70.0 + rng.uniform(-2, 2)) / 3.6
        r = _yaw_rate(t, swa)
        rows = np.column_stack([t, np.rad2deg(swa) + rng.normal(0, 0.1, t.size),
                                np.rad2deg(r) + rng.normal(0, 0.1, t.size),
                                vx * r + rng.normal(0, 0.03, t.size),
                                np.full(t.size, vx * 3.6) + rng.normal(0, 0.05, t.size)])
        np.savetxt(folder / f"run{i + 1:04d}.csv", rows, delimiter=",", header="t,SWA,YawRate,Ay,vx",
                   comments="", fmt="%.5f")


def make_campaign(folder: Path, runs: int, duration: float = 30.0) -> Path:
    """Runs and spec in ``folder`` (the FMU is built into it on the first validation)."""
    folder = Path(folder)
    write_runs(folder / "runs", runs, duration)
    spec = folder / "spec.yaml"
    spec.write_text(textwrap.dedent(f"""\
        vdspec: 1
        project: {{name: Executor benchmark, purpose: Time the executors.}}
        requirements:
          - {{id: REQ-1, title: Step response, text: Gains and peak times within the interval.}}
        model:
          fmu: {folder / 'single_track.fmu'}
          fmu_source: {ROOT / 'models' / 'single_track'}
          inputs: {{steering_wheel_angle: swa, speed: vx}}
          outputs: {{yaw_rate: r, lateral_acceleration: ay}}
          parameters: {ROOT / 'models' / 'single_track_parameters.yaml'}
        maneuvers:
          - id: STEP
            type: iso7401-step
            runs: runs/run*.csv
            channels:
              time: {{column: t, unit: s}}
              steering_wheel_angle: {{column: SWA, unit: deg}}
              yaw_rate: {{column: YawRate, unit: deg/s}}
              lateral_acceleration: {{column: Ay, unit: m/s^2}}
              speed: {{column: vx, unit: km/h}}
            criteria:
              - {{id: C-GAIN, verifies: [REQ-1], metric: steady_state_gain,
                 signals: [yaw_rate, lateral_acceleration], allowance: 5 %}}
              - {{id: C-PEAK-TIME, verifies: [REQ-1], metric: peak_time, signals: [yaw_rate],
                 allowance: 0.05 s}}
              - {{id: C-EDZ, verifies: [REQ-1], metric: edz, signals: [yaw_rate],
                 exclude: [-0.1 s, 0.8 s], allowance: 5 %}}
        """))
    return spec
