"""Synthetic ISO 4138 steady-state circular runs of a linear single-track vehicle with known
cornering stiffnesses, and a project that analyses them with a Python model
(tests/test_steady_state_circular.py).

The vehicle (``VEHICLE``): m, Iz, lf, lr, cf, cr, steering ratio. Its steady state is known in
closed form (models/README.md, the memo /tmp/research/iso4138.md section 3.1):

    delta = L/R + U a_y,  U = m/L (lr/cf - lf/cr)           (rad/(m/s^2), road wheel)
    beta  = lr/R - m lf a_y / (L cr)
    r/delta_H = v / (i_s (L + U v^2)),  v_char = sqrt(L/U)

``constant_radius_run`` holds test speeds on a circle of radius R (the steering set to the
steady-state angle of each speed: the ideal path-following driver), ``constant_steer_run`` holds
the hand wheel and steps the speed, ``ramp_run`` raises the speed continuously. The records are
integrated (RK4) at the sample time, so transients are real; noise is white, seeded.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from synthetic_project import fill, write_project

VEHICLE = {"m": 1300.0, "Iz": 2000.0, "lf": 1.05, "lr": 1.55, "cf": 80000.0, "cr": 100000.0,
           "steering_ratio": 16.0}
DT = 0.04
NOISE = {"SWA": 0.05, "YawRate": 0.05, "Ay": 0.02, "vx": 0.05, "Beta": 0.02}  # deg, deg/s, m/s^2, km/h, deg


def wheelbase(p=VEHICLE) -> float:
    return p["lf"] + p["lr"]


def understeer(p=VEHICLE) -> float:
    """U = m/L (lr/cf - lf/cr), rad/(m/s^2)."""
    return p["m"] / wheelbase(p) * (p["lr"] / p["cf"] - p["lf"] / p["cr"])


def side_slip_gradient(p=VEHICLE) -> float:
    """d beta / d a_y on a constant radius: -m lf / (L cr), rad/(m/s^2)."""
    return -p["m"] * p["lf"] / (wheelbase(p) * p["cr"])


def yaw_gain(v: float, p=VEHICLE) -> float:
    """r / delta_H = v / (i_s (L + U v^2)), 1/s."""
    return v / (p["steering_ratio"] * (wheelbase(p) + understeer(p) * v * v))


def steady_swa(v: float, radius: float, p=VEHICLE) -> float:
    """The hand-wheel angle of steady driving at v on the radius (rad)."""
    return p["steering_ratio"] * (wheelbase(p) / radius + understeer(p) * v * v / radius)


MODEL_PY = '''\
"""A linear single-track model (RK4), states side slip beta and yaw rate r."""
import numpy as np


def _f(x, delta, vx, p):
    beta, r = x
    af = delta - beta - p["lf"] * r / vx
    ar = -beta + p["lr"] * r / vx
    fyf, fyr = p["cf"] * af, p["cr"] * ar
    return np.array([(fyf + fyr) / (p["m"] * vx) - r, (p["lf"] * fyf - p["lr"] * fyr) / p["Iz"]])


def simulate(t, inputs, p):
    delta = np.asarray(inputs["swa"], float) / p["steering_ratio"]
    vx = np.maximum(np.asarray(inputs["vx"], float), 1.0)
    x = np.array([0.0, 0.0]) if delta[0] == 0 else _steady(delta[0], vx[0], p)
    beta, r = np.zeros(t.size), np.zeros(t.size)
    beta[0], r[0] = x
    for k in range(1, t.size):
        h = t[k] - t[k - 1]
        d, v = 0.5 * (delta[k - 1] + delta[k]), 0.5 * (vx[k - 1] + vx[k])
        k1 = _f(x, delta[k - 1], vx[k - 1], p)
        k2 = _f(x + 0.5 * h * k1, d, v, p)
        k3 = _f(x + 0.5 * h * k2, d, v, p)
        k4 = _f(x + h * k3, delta[k], vx[k], p)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        beta[k], r[k] = x
    fyf = p["cf"] * (delta - beta - p["lf"] * r / vx)
    fyr = p["cr"] * (-beta + p["lr"] * r / vx)
    return {"r": r, "ay": (fyf + fyr) / p["m"], "beta": beta}


def _steady(delta, v, p):
    L = p["lf"] + p["lr"]
    U = p["m"] / L * (p["lr"] / p["cf"] - p["lf"] / p["cr"])
    r = v * delta / (L + U * v * v)
    ay = v * r
    beta = p["lr"] * r / v - p["m"] * p["lf"] * ay / (L * p["cr"])
    return np.array([beta, r])
'''


def _model():
    namespace: dict = {}
    exec(compile(MODEL_PY, "<synthetic single track>", "exec"), namespace)
    return namespace["simulate"]


def smooth_steps(t, levels, t_first: float, hold: float, change: float) -> np.ndarray:
    """levels[0] until t_first + hold, then raised-cosine changes of ``change`` s to each next
    level, each held ``hold`` s."""
    y = np.full(t.size, float(levels[0]))
    t0 = t_first + hold
    for a, b in zip(levels[:-1], levels[1:], strict=True):
        s = np.clip((t - t0) / change, 0.0, 1.0)
        y = np.where(t >= t0, a + (b - a) * (0.5 - 0.5 * np.cos(np.pi * s)), y)
        t0 += change + hold
    return y


def record(t, swa, v, p=VEHICLE, rng=None, noise=NOISE, offsets=None) -> dict:
    """The file's columns (deg, deg/s, m/s^2, km/h, deg) of the vehicle driven by swa, v."""
    out = _model()(t, {"swa": swa, "vx": v}, p)
    cols = {"t": t, "SWA": np.degrees(swa), "YawRate": np.degrees(out["r"]), "Ay": out["ay"],
            "vx": v * 3.6, "Beta": np.degrees(out["beta"])}
    for k, off in (offsets or {}).items():
        cols[k] = cols[k] + off
    if rng is not None:
        for k, s in noise.items():
            cols[k] = cols[k] + rng.normal(0.0, s, t.size)
    return cols


AY_LEVELS = tuple(np.arange(0.5, 6.01, 0.5))   # m/s^2, the test points of the circle
V_LEVELS = tuple(np.arange(6.0, 22.1, 2.0))     # m/s, the test speeds with the wheel held


def speeds_for(ay_levels, radius: float) -> np.ndarray:
    return np.sqrt(np.asarray(ay_levels, float) * radius)


def constant_radius_run(rng, radius: float = 100.0, ay_levels=AY_LEVELS, hold: float = 6.0,
                        change: float = 3.0, straight: float = 3.0, p=VEHICLE, noise=NOISE, offsets=None):
    """Straight at the first speed, steer-in, then test speeds on the circle (steering set to
    each speed's steady angle: an ideal driver)."""
    v_levels = speeds_for(ay_levels, radius)
    total = straight + 1.0 + len(v_levels) * hold + (len(v_levels) - 1) * change
    t = np.round(np.arange(0.0, total, DT), 10)
    v = smooth_steps(t, v_levels, straight + 1.0, hold, change)
    swa_circle = np.array([steady_swa(x, radius, p) for x in v])
    steer_in = np.clip((t - straight) / 1.0, 0.0, 1.0)
    swa = swa_circle * (0.5 - 0.5 * np.cos(np.pi * steer_in))
    return record(t, swa, v, p, rng, noise, offsets)


def constant_steer_run(rng, swa_deg: float = 40.0, v_levels=V_LEVELS, hold: float = 6.0,
                       change: float = 3.0, straight: float = 3.0, p=VEHICLE, noise=NOISE):
    total = straight + 1.0 + len(v_levels) * hold + (len(v_levels) - 1) * change
    t = np.round(np.arange(0.0, total, DT), 10)
    v = smooth_steps(t, v_levels, straight + 1.0, hold, change)
    s = np.clip((t - straight) / 1.0, 0.0, 1.0)
    swa = np.radians(swa_deg) * (0.5 - 0.5 * np.cos(np.pi * s))
    return record(t, swa, v, p, rng, noise)


def ramp_run(rng, ay_rate: float, radius: float = 100.0, ay_from: float = 0.3, ay_to: float = 5.0,
             straight: float = 3.0, settle: float = 5.0, ax_max: float = 0.25, p=VEHICLE, noise=NOISE):
    """Constant radius with a continuous speed increase: v^2/R rises at ``ay_rate`` (m/s^3)
    where the longitudinal acceleration stays below ``ax_max`` (dv/dt = min(ax_max, R ay_rate /
    (2 v)), as the data generator's ramp), until v^2/R reaches ``ay_to``."""
    t0 = straight + 1.0 + settle
    v_end = math.sqrt(ay_to * radius)
    v, t_, vk, tk = [], [], math.sqrt(ay_from * radius), 0.0
    while vk < v_end:  # the ramp on the grid (Euler is exact enough: dv/dt changes slowly)
        t_.append(tk)
        v.append(vk)
        vk += DT * min(ax_max, radius * ay_rate / (2 * vk))
        tk += DT
    t = np.round(np.arange(0.0, t0 + tk, DT), 10)
    v = np.interp(t - t0, t_, v, left=v[0], right=v[-1])
    swa_circle = np.array([steady_swa(x, radius, p) for x in v])
    s = np.clip((t - straight) / 1.0, 0.0, 1.0)
    swa = swa_circle * (0.5 - 0.5 * np.cos(np.pi * s))
    return record(t, swa, v, p, rng, noise)


def write_csv(path: Path, cols: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, np.column_stack(list(cols.values())), delimiter=",", header=",".join(cols),
               comments="", fmt="%.7g")


def write_runs(folder: Path, make, n: int = 4, seed: int = 4138) -> list[Path]:
    paths = []
    for i in range(n):
        path = folder / f"run{i + 1:02d}.csv"
        write_csv(path, make(np.random.default_rng([seed, i])))
        paths.append(path)
    return paths


SPEC = """\
vdspec: 1
project: {name: Synthetic steady-state circular, purpose: Test the ISO 4138 plug-in}
real_events: [{id: RE-1, title: Steady cornering}]
requirements:
  - {id: REQ-1, title: Understeer, derived_from: [RE-1]}
  - {id: REQ-2, title: Cross plots, derived_from: [RE-1]}
model:
  python: model.py:simulate
  inputs: {steering_wheel_angle: swa, speed: vx}
  outputs: {yaw_rate: r, lateral_acceleration: ay, side_slip_angle: beta}
  parameters: @PARAMS@
maneuvers:
  - id: SSC
    type: iso4138-steady-state-circular
    runs: runs/run*.csv
    channels:
      time: {column: t, unit: s}
      steering_wheel_angle: {column: SWA, unit: deg}
      yaw_rate: {column: YawRate, unit: deg/s}
      lateral_acceleration: {column: Ay, unit: m/s^2}
      speed: {column: vx, unit: km/h}
      side_slip_angle: {column: Beta, unit: deg}
@ANALYSIS@
    criteria:
@CRITERIA@
"""

ANALYSIS = """\
analysis:
  sample_time: 0.04 s
  method: constant-radius
  wheelbase: 2.6 m
  steering_ratio: 16
  zero_window: [0 s, 2.5 s]
"""

# constant radius: only the metrics that do not depend on the path (README.md, "Refused")
CRITERIA = """\
- {id: C-US, verifies: [REQ-1], metric: understeer_gradient, signals: [lateral_acceleration], allowance: 10 %}
- {id: C-GAIN, verifies: [REQ-1], metric: steady_state_gain, signals: [yaw_rate], allowance: 3 %}
- {id: C-VCH, verifies: [REQ-1], metric: characteristic_speed, signals: [lateral_acceleration], allowance: 10 %}
- {id: C-DU, verifies: [REQ-2], metric: understeer_angle_curve, signals: [lateral_acceleration], allowance: 0.05 deg}
"""

#: the path-dependent metrics: refused on a constant radius, judged with the wheel held
PATH_CRITERIA = """\
- {id: C-SWAG, verifies: [REQ-1], metric: steering_wheel_angle_gradient, signals: [lateral_acceleration], \
allowance: 10 %}
- {id: C-BETA, verifies: [REQ-1], metric: side_slip_gradient, signals: [side_slip_angle], allowance: 10 %}
- {id: C-AYMAX, verifies: [REQ-1], metric: max_lateral_acceleration, signals: [lateral_acceleration], allowance: 2 %}
- {id: C-SWA, verifies: [REQ-2], metric: steering_wheel_angle_curve, signals: [lateral_acceleration], allowance: 1 deg}
- {id: C-BETA-CURVE, verifies: [REQ-2], metric: side_slip_angle_curve, signals: [side_slip_angle], allowance: 0.05 deg}
"""

ANALYSIS_STEER = ANALYSIS.replace("method: constant-radius", "method: constant-steering-wheel-angle")


def project(folder: Path, params=None, make=None, analysis: str = ANALYSIS, criteria: str = CRITERIA,
            n: int = 4) -> Path:
    """A project of ``n`` runs made by ``make(rng)`` (default constant radius) and the model
    with ``params`` (default the vehicle's own: the right model)."""
    make = make or constant_radius_run
    spec = fill(SPEC, dict(params or VEHICLE), criteria, analysis)
    return write_project(folder, MODEL_PY, spec, lambda d: write_runs(d, make, n))
