"""Reference implementation of the linear single-track model of models/single_track (test helper).

Same equations as models/single_track/sources/single_track.c, written independently in NumPy /
SciPy: the state-space matrices, the closed-form steady state, and a model function usable as a
vdspec Python model (``simulate(t, inputs, parameters)``).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.signal import lsim

DEFAULTS = {
    "m": 1300.0,
    "Iz": 2000.0,
    "lf": 1.05,
    "lr": 1.55,
    "cf": 90000.0,
    "cr": 100000.0,
    "steering_ratio": 16.0,
    "v_min": 1.0,
}


def params(**overrides) -> dict[str, float]:
    p = dict(DEFAULTS)
    p.update(overrides)
    return p


def state_space(vx: float, p: dict[str, float]):
    """x = [beta, r], u = [swa]; y = [r, ay, beta]."""
    m, Iz, lf, lr, cf, cr, i_s = (p[k] for k in ("m", "Iz", "lf", "lr", "cf", "cr", "steering_ratio"))
    A = np.array([
        [-(cf + cr) / (m * vx), (cr * lr - cf * lf) / (m * vx**2) - 1.0],
        [(cr * lr - cf * lf) / Iz, -(cf * lf**2 + cr * lr**2) / (Iz * vx)],
    ])
    B = np.array([[cf / (m * vx)], [cf * lf / Iz]]) / i_s
    # ay = vx*(beta' + r) = vx*(A[0] x + B[0] u) + vx*r
    C = np.array([
        [0.0, 1.0],
        vx * A[0] + np.array([0.0, vx]),
        [1.0, 0.0],
    ])
    D = np.array([[0.0], [vx * B[0, 0]], [0.0]])
    return A, B, C, D


def understeer_gradient(p: dict[str, float]) -> float:
    """K in r/delta = vx / (L (1 + K vx^2)), s^2/m^2; > 0 understeer."""
    L = p["lf"] + p["lr"]
    return p["m"] / L**2 * (p["lr"] / p["cf"] - p["lf"] / p["cr"])


def steady_yaw_gain(vx: float, p: dict[str, float]) -> float:
    """Steady-state yaw rate per road-wheel angle (1/s)."""
    L = p["lf"] + p["lr"]
    return vx / (L * (1.0 + understeer_gradient(p) * vx**2))


def lsim_reference(t, swa, vx: float, p: dict[str, float]) -> dict[str, np.ndarray]:
    """Exact response to the linearly interpolated input (first-order hold) at constant speed."""
    A, B, C, D = state_space(vx, p)
    _, y, _ = lsim((A, B, C, D), U=np.asarray(swa, float), T=np.asarray(t, float), interp=True)
    return {"r": y[:, 0], "ay": y[:, 1], "beta": y[:, 2]}


def derivatives(swa: float, vx: float, beta: float, r: float, p: dict[str, float]):
    if not vx >= p["v_min"]:
        return 0.0, 0.0, vx * r
    delta = swa / p["steering_ratio"]
    fyf = p["cf"] * (delta - beta - p["lf"] * r / vx)
    fyr = p["cr"] * (-beta + p["lr"] * r / vx)
    ay = (fyf + fyr) / p["m"]
    return ay / vx - r, (p["lf"] * fyf - p["lr"] * fyr) / p["Iz"], ay


def ivp_reference(t, swa, vx, p: dict[str, float], rtol: float = 1e-10) -> dict[str, np.ndarray]:
    """solve_ivp of the nonlinear-in-speed equations, inputs interpolated linearly."""
    t = np.asarray(t, float)
    swa = np.asarray(swa, float)
    vx = np.asarray(vx, float)

    def rhs(tt, x):
        db, dr, _ = derivatives(np.interp(tt, t, swa), np.interp(tt, t, vx), x[0], x[1], p)
        return [db, dr]

    sol = solve_ivp(rhs, (t[0], t[-1]), [0.0, 0.0], t_eval=t, rtol=rtol, atol=1e-12, method="DOP853",
                    max_step=float(np.min(np.diff(t))))
    beta, r = sol.y
    ay = np.array([derivatives(s, v, b, rr, p)[2] for s, v, b, rr in zip(swa, vx, beta, r, strict=True)])
    return {"r": r, "ay": ay, "beta": beta}


def simulate(t, inputs, parameters):
    """vdspec Python model: the same single-track model by solve_ivp."""
    p = params(**parameters)
    return ivp_reference(t, inputs["swa"], inputs["vx"], p, rtol=1e-8)
