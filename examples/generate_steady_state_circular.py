"""Generate the bundled example's steady-state circular "measurements" (synthetic, reproducible).

    .venv/bin/python examples/generate_steady_state_circular.py   # writes data/steady_state_circular/

ISO 4138 steady-state circular driving, two of its open-loop methods, each with discrete test
speeds (ISO 4138 8.4.2.2 / 8.5.2.2: the speed raised in steps, the car held steady at each),
RIGHT-hand turns:

* Method 1, constant radius (``constant_radius/run*.csv``): a 100 m circle, the driver keeps the
  car on the line (closed loop, a preview driver adapted from examples/generate_lane_change.py,
  with a slow trim that learns the car's understeer), test speeds from about 20 km/h in steps of
  0.5 m/s^2 of lateral acceleration up to the last test speed (``ay_end``);
* Method 2, constant steering-wheel angle (``constant_steer/run*.csv``): the hand wheel is turned
  to the angle that gives a 100 m circle at 20 km/h and held (open loop), the same test speeds.

Every file starts with a few seconds of straight driving at the initial speed (the zero reference
for the sensor offsets), then the entry (or steer-in), a hold at the initial speed, and the test
speeds (``LevelEngineer``).  Why not the continuous slow speed increase most teams drive: it is
not steady for this front-driven car, the longitudinal acceleration adds understeer
(``ramp_bias``, quantified in the data README).

The "real car" is the step-steer example's test vehicle (examples/test_vehicle.py: commonroad
multibody model, steering ratio, servo, cruise control).  Two things are added here without editing
test_vehicle.py: the cruise control follows a *ramped* set speed with an acceleration feedforward
(``RampCruiseVehicle``), and a closed-loop integrator that continues the state every 10 ms and can
stop a run on a condition (``drive``).  The multibody model is watched while it runs
(``SanityError``): inner-wheel load, side slip and yaw rate must stay plausible, so a run can never
silently continue into the region where the model breaks down (``probe_limit`` finds it).

Sensors: the step generator's noise and per-run offsets for SWA, YawRate, Ay and vx, plus side
slip (optical sensor), roll angle and longitudinal acceleration (inertial platform).  Files are
written at 25 Hz (the simulation runs at 100 Hz) to keep the long runs small.

The characteristic values of ISO 4138 (steering-wheel angle gradient, understeer gradient, side
slip and roll gradients, yaw-rate gain, characteristic speed) are computed from the written files
by ``characteristic_values`` (an implementation of the memo's definitions, independent of vdspec)
and from the linear single-track parameters (``single_track_values``), and both go into the data
README as a cross-check for vdspec's own metrics.

Deterministic: run r of method m draws from numpy.random.default_rng([seed, m, r]) (m = 1 constant
radius, m = 2 constant steering-wheel angle; seed 4138 by default), so a run does not depend on
how many runs are generated, and running the generator twice gives byte-identical files.
Requires the optional dependency group ``generate``.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import sys
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.signal import butter, lfilter


def _load_example(name: str, filename: str):
    """An examples/ module by path under a private name (examples/ is not a package)."""
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, Path(__file__).resolve().with_name(filename))
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


# the other generators load test_vehicle.py under this same private name, so all share one module
tv = _load_example("_vdspec_example_test_vehicle", "test_vehicle.py")
step = _load_example("_vdspec_example_generate_step_steer", "generate_step_steer.py")

ROOT = Path(__file__).resolve().parents[1]
SEED = 4138  # ISO 4138, like 7401 (ISO 7401) for the step and 3888 for the lane change
N_RUNS = 4  # per method; ISO 19364 asks for at least three physical runs
DT = 0.01  # s: driver period and simulation output grid (100 Hz)
DECIMATE = 4  # files are written at 100 Hz / 4 = 25 Hz (steady holds; keeps the files small)
METHODS = {1: "constant_radius", 2: "constant_steer"}

# --- the protocol -------------------------------------------------------------------------------
RADIUS = 100.0  # m, the circle of method 1 (ISO 4138's preferred radius; see the README)
V0_KMH = 20.0  # km/h, nominal initial speed of both methods
AY_STEP = 0.45  # m/s^2 between test speeds (ISO 4138:2021 8.3: increments of a_y no larger than 0.5;
# 0.45 leaves room for the engineer's speed choice, which lands within a few hundredths)
# last test speed: 0.8 of the test vehicle's limit on the 100 m circle (``probe_limit``, computed at
# every generation like the sweep's amplitude) or AY_END_CAP, whichever is lower, rounded down to
# AY_END_GRID (a protocol value)
AY_END_CAP = 7.5  # m/s^2
AY_END_GRID = 0.5  # m/s^2
# the continuous ramp of ``probe_limit`` and ``ramp_bias`` (not used for the runs, see the README)
RAMP_AY_RATE = 0.1  # m/s^3, rise of v^2/R
RAMP_AX_MAX = 0.3  # m/s^2, cap of the longitudinal acceleration
SWA_ROUND_DEG = 0.1  # method 2's hand-wheel angle is a protocol value rounded to this

# --- what varies run to run (uniform ranges) -----------------------------------------------------
V0_SET_KMH = (19.0, 21.0)  # initial set speed
STRAIGHT_S = (3.0, 4.0)  # straight driving at the start of the file (zero reference)
HOLD_S = (5.0, 7.0)  # on the circle at the initial speed (first test speed), settling included
TRANS_ACC = (0.6, 0.8)  # m/s^2, peak acceleration of the speed change between test speeds up to
# a target of 3 m/s^2, less above (x max(0.4, 1 - 0.15 (target - 3)): front-drive traction near the limit
# disturbs the path) ...
SETTLE_S = (1.5, 2.0)  # ... then this long to settle (+ 0.4 s per m/s^2 of target above 3) ...
LEVEL_HOLD_S = (2.5, 3.0)  # ... and this long held steady (the engineer reads a_y over it)
# method 1 driver (preview driver of generate_lane_change.py, adapted to a circle)
LINE_OFFSET = (-0.3, 0.3)  # m, the driver's line relative to the painted 100 m circle (+ = outside)
ANTICIPATION_S = (0.30, 0.36)  # T_a, the line's curvature read v*T_a ahead ...
GAIN_A = (1.00, 1.06)  # ... with this gain
PREVIEW_S = (0.9, 1.1)  # T_p, aim point v*T_p ahead ...
GAIN_C = (0.8, 0.9)  # ... gain on the predicted lateral error ...
HEADING = (0.9, 1.1)  # ... and weight H of its heading part
TRIM_S = (6.0, 10.0)  # T_i, time constant of the driver's slow trim (learning the car's understeer)
DELAY_S = (0.12, 0.18)  # reaction delay, rounded to the 10 ms period
HAND_LAG_S = (0.08, 0.12)  # first-order lag of the hands
JITTER_DEG = (0.15, 0.3)  # std of the hand jitter (deg hand wheel), 2 Hz band
JITTER_BANDWIDTH_HZ = 2.0
# method 2 driver: turns the wheel in and holds it (by hand, no steering stop)
STEER_IN_S = (1.2, 1.8)  # duration of the smooth steer-in after the straight
SWA_SET_ERR_DEG = (-0.3, 0.3)  # how far from the protocol angle the driver holds the wheel
HOLD_WOBBLE_DEG = (0.03, 0.1)  # three slow hold corrections (deg each) ...
HOLD_WOBBLE_HZ = (0.05, 0.5)  # ... at these frequencies

# --- sensors ------------------------------------------------------------------------------------
COLUMNS = ("t", "SWA", "YawRate", "Ay", "vx", "Beta", "Roll", "Ax")
FORMATS = ("%.2f", "%.4f", "%.4f", "%.5f", "%.4f", "%.4f", "%.4f", "%.5f")
# white-noise std and per-run offset std (normal); the first four are the step generator's
NOISE = dict(step.NOISE, Beta=0.05, Roll=0.02, Ax=0.03)  # deg, deg/s, m/s^2, km/h, deg, deg, m/s^2
OFFSET = dict(step.OFFSET, Beta=0.05, Roll=0.05, Ax=0.03)

# --- sanity limits of the multibody model (checked every 10 ms) ----------------------------------
MIN_WHEEL_LOAD = 0.10  # fraction of the wheel's static load; below this the run is refused
MAX_BETA_DEG = 8.0
# evaluation ranges of ``characteristic_values``
AY_LINEAR = (0.4, 3.1)  # m/s^2, the linear range where the low-a_y gradients are fitted (levels 0.5-3)
AY_LOCAL = (4.0, 5.0, 6.0)  # m/s^2, local gradients (fit over +-LOCAL_BAND) in the nonlinear range
LOCAL_BAND = 0.75  # m/s^2 (three test speeds)
V_GAIN_KMH = 60.0  # km/h, the speed at which the steady yaw-rate gain is reported
STEADY_ACC = 0.05  # m/s^2: |dv/dt| below this (2 s regression of vx) counts as constant speed ...
STEADY_MIN_S = 2.0  # ... for at least this long: a steady segment ...
POINT_S = 2.0  # ... whose last POINT_S seconds make one steady-state point


class SanityError(RuntimeError):
    """The multibody model left the region where it is trusted (a run is never written then)."""


# --- the test vehicle with a ramped cruise control -------------------------------------------------


class SpeedProfile:
    """Set speed v(t) (m/s) and its derivative a(t) (m/s^2), sampled on a uniform grid from t0.

    Held at v0 until ``t_ramp``; then the acceleration blends in smoothly (raised cosine over
    ``blend`` s) to a(v) = min(ax_max, R * ay_rate / (2 v)), i.e. the nominal lateral acceleration
    v^2/R rises at ay_rate once the longitudinal-acceleration cap no longer binds.  The speed is
    integrated on the grid (trapezoidal), so the profile is deterministic and exactly the same on
    every machine.
    """

    def __init__(self, v0: float, t_ramp: float, ay_rate: float, ax_max: float, radius: float,
                 t0: float, t1: float, dt: float = DT / 10, blend: float = 2.0):
        n = int(round((t1 - t0) / dt)) + 1
        t = t0 + np.arange(n) * dt
        v = np.empty(n)
        a = np.empty(n)
        v[0] = v0
        for k in range(n):
            s = 0.0 if t[k] <= t_ramp else (1.0 if t[k] >= t_ramp + blend else
                                             0.5 - 0.5 * math.cos(math.pi * (t[k] - t_ramp) / blend))
            a[k] = s * min(ax_max, radius * ay_rate / (2.0 * v[k]))
            if k + 1 < n:
                # predictor-corrector (Heun) step of dv/dt = a(v, t)
                vp = v[k] + dt * a[k]
                tn = t[k + 1]
                sn = 0.0 if tn <= t_ramp else (1.0 if tn >= t_ramp + blend else
                                                0.5 - 0.5 * math.cos(math.pi * (tn - t_ramp) / blend))
                an = sn * min(ax_max, radius * ay_rate / (2.0 * vp))
                v[k + 1] = v[k] + 0.5 * dt * (a[k] + an)
        self.t, self.v, self.a = t, v, a
        self._v = tv.SampledSignal(t0, dt, v)
        self._a = tv.SampledSignal(t0, dt, a)

    def __call__(self, t: float) -> tuple[float, float]:
        return self._v(t), self._a(t)

    def time_at_speed(self, v: float) -> float:
        """First time the set speed reaches v (linear interpolation); inf if never."""
        k = int(np.argmax(self.v >= v))
        if self.v[k] < v:
            return math.inf
        if k == 0:
            return float(self.t[0])
        return float(self.t[k - 1] + (v - self.v[k - 1]) / (self.v[k] - self.v[k - 1]) * (self.t[k] - self.t[k - 1]))


class StepSpeedProfile:
    """Set speed held at test speeds and changed between them by raised-cosine transitions.

    ``add(t0, v, a_peak)`` starts a change from the current level to v at t0 lasting
    T = pi |dv| / (2 a_peak), so that the acceleration is a half sine with peak a_peak.  Segments are
    added while a run is being driven (by ``LevelEngineer``), always at the start of a 10 ms
    period, so the profile is deterministic."""

    def __init__(self, v0: float):
        self.v0 = float(v0)
        self.segments: list[tuple[float, float, float, float]] = []  # (t0, T, v_from, v_to)

    @property
    def level(self) -> float:
        return self.segments[-1][3] if self.segments else self.v0

    def add(self, t0: float, v: float, a_peak: float) -> float:
        v_from = self.level
        T = math.pi * abs(v - v_from) / (2.0 * a_peak)
        self.segments.append((float(t0), float(T), v_from, float(v)))
        return T

    def __call__(self, t: float) -> tuple[float, float]:
        for t0, T, va, vb in reversed(self.segments):
            if t >= t0:
                tau = t - t0
                if tau >= T:
                    return vb, 0.0
                w = math.pi / T
                return va + (vb - va) * (0.5 - 0.5 * math.cos(w * tau)), (vb - va) * 0.5 * w * math.sin(w * tau)
        return self.v0, 0.0


class LevelEngineer:
    """The test engineer's speed protocol, discrete test speeds (ISO 4138 8.4.2.2 / 8.5.2.2).

    A callable for ``drive``'s ``stop``: it sees the (noise-free) state every 10 ms.  Over the hold
    of each test speed it averages the lateral acceleration vx*r (what the engineer reads on the
    display); at the end of the hold it picks the test speed for the next target (AY_STEP, 2 AY_STEP,
    ..., and ``ay_last`` once the next multiple would come within AY_STEP/2 of it or beyond) and
    starts the speed change; after the hold at
    ``ay_last`` the run ends.  The next speed: v^2 = aim * R(v^2), aim = min(target, reading +
    AY_STEP), the path radius R = v^2/a_y extrapolated linearly in v^2 from the last three holds
    (constant on a constant radius; growing in method 2, where the circle widens with speed).
    Above a target of 3 m/s^2 the speed change is gentler and the settling longer (TRANS_ACC,
    SETTLE_S): near the limit the front-drive traction of a brisk speed change pushes the car wide
    and the closed loop takes seconds to settle.
    """

    def __init__(self, profile: StepSpeedProfile, first_hold_end: float, ay_last: float, trans_acc: float,
                 settle: float, hold: float, step: float = AY_STEP):
        self.profile = profile
        self.ay_last = ay_last
        self.trans_acc = trans_acc
        self.settle = settle
        self.hold = hold
        self.step = step
        self.h0, self.h1 = first_hold_end - hold, first_hold_end
        self.target = None
        self.acc: list[float] = []
        self.vacc: list[float] = []
        self.levels: list[dict] = []

    def __call__(self, tk: float, z: np.ndarray) -> bool:
        if self.h0 - 1e-9 <= tk < self.h1 - 1e-9:
            self.acc.append(float(z[tv.IX_VX] * z[tv.IX_YAW_RATE]))
            self.vacc.append(float(z[tv.IX_VX]))
            return False
        if tk < self.h1 - 1e-9:
            return False
        ay, v = float(np.mean(self.acc)), float(np.mean(self.vacc))
        self.levels.append({"target": self.target, "t0": self.h0, "t1": self.h1, "ay": ay, "v": v})
        self.acc, self.vacc = [], []
        if self.target is not None and self.target >= self.ay_last - 1e-9:
            return True
        target = self.step if self.target is None else self.target + self.step
        if target > self.ay_last - 0.5 * self.step:
            target = self.ay_last
        aim = min(target, ay + self.step)  # never plan more than one step above the reading
        R = v * v / ay
        s = 0.0
        if len(self.levels) >= 3:  # dR/d(v^2), least squares over the last three holds
            x = np.array([lv["v"] ** 2 for lv in self.levels[-3:]])
            y = np.array([lv["v"] ** 2 / lv["ay"] for lv in self.levels[-3:]])
            s = float(np.polyfit(x, y, 1)[0])
            if not (0.0 <= s * aim < 0.5):
                s = 0.0
        v2 = aim * (R - s * v * v) / (1.0 - aim * s)
        # the set speed differs a little from the mean speed (cornering drag, cruise control): scale it
        v_set = self.profile.level * math.sqrt(v2) / v
        self.target = target
        high = max(0.0, target - 3.0)
        T = self.profile.add(tk, v_set, self.trans_acc * max(0.4, 1.0 - 0.15 * high))
        self.h0 = tk + T + self.settle + 0.4 * high
        self.h1 = self.h0 + self.hold
        return False


class RampCruiseVehicle(tv.TestVehicle):
    """The test vehicle whose cruise control follows a speed profile (a float works as before).

    ``v_set`` is a float or a callable t -> (set speed, its derivative) (``SpeedProfile``,
    ``StepSpeedProfile``).  Cruise control: u_acc = a_set(t) + kp (v_set(t) - vx) + ki * integral,
    the PI of test_vehicle.py with the set speed's derivative as feedforward (a speed controller, or
    a driver, anticipates a speed change it knows).  Everything else is TestVehicle._rhs unchanged.
    """

    __test__ = False

    def _rhs(self, t, z, swa, v_set):
        if not callable(v_set):
            return super()._rhs(t, z, swa, v_set)
        c = self.config
        x = z[: tv.N_MB].tolist()
        rate = z[tv.IX_SERVO_RATE]
        cmd = swa(t) / c.steering_ratio
        rate_dot = c.servo_wn**2 * (cmd - x[tv.IX_DELTA]) - 2.0 * c.servo_zeta * c.servo_wn * rate
        if abs(rate) >= c.servo_rate_limit and rate_dot * rate > 0.0:
            rate_dot = 0.0
        u_steer = min(max(rate, -c.servo_rate_limit), c.servo_rate_limit)
        v, a = v_set(t)
        err = v - x[tv.IX_VX]
        u_acc = a + c.cc_kp * err + c.cc_ki * z[tv.IX_CC_INT]
        f = self._f(x, [u_steer, u_acc], self.p)
        f.append(rate_dot)
        f.append(err)
        return f, u_steer, u_acc


def wheel_loads(z: np.ndarray, p) -> np.ndarray:
    """Vertical tyre forces (N) LF, RF, LR, RR, exactly as vehicle_dynamics_mb computes them.

    In a right-hand turn (SAE) the package's "right" wheels are the inner ones."""
    xf, phf, xr, phr = z[16], z[13], z[21], z[18]
    return np.array([
        (xf + p.R_w * (math.cos(phf) - 1) - 0.5 * p.T_f * math.sin(phf)) * p.K_zt,
        (xf + p.R_w * (math.cos(phf) - 1) + 0.5 * p.T_f * math.sin(phf)) * p.K_zt,
        (xr + p.R_w * (math.cos(phr) - 1) - 0.5 * p.T_r * math.sin(phr)) * p.K_zt,
        (xr + p.R_w * (math.cos(phr) - 1) + 0.5 * p.T_r * math.sin(phr)) * p.K_zt,
    ])


def static_wheel_loads(p) -> np.ndarray:
    fz_f, fz_r = tv.static_axle_loads(p)
    return np.array([fz_f, fz_f, fz_r, fz_r]) / 2.0


def drive(vehicle: RampCruiseVehicle, driver, profile, t_max: float, stop=None,
          x0: float = 0.0, y0: float = 0.0, settle: float | None = None, check: bool = True) -> dict:
    """Run the test vehicle with a driver sampled every DT (test_vehicle.simulate_closed_loop,
    extended by a ramped set speed, a stop condition and the sanity checks).

    ``driver(t_k, z_k, swa_k)`` returns the hand-wheel angle (rad) at t_k + DT (linear in between);
    ``stop(t_k, z_k)`` ends the run after the sample t_k when it returns True.  The run starts at
    t = -settle (default: the config's settle_time) at (x0, y0), heading 0, at the profile's speed
    and the driver's initial angle; the samples from t = 0 are returned (the signals of
    ``TestVehicle.simulate`` plus x, y, yaw, the four wheel loads and the stop time).  With
    ``check`` every sample is checked against the sanity limits (``SanityError``).
    """
    c = vehicle.config
    p = vehicle.p
    settle = c.settle_time if settle is None else settle
    n_pre = int(round(settle / DT))
    n_max = int(round(t_max / DT)) + 1
    t0 = -n_pre * DT
    swa = float(getattr(driver, "initial", 0.0))
    v_init = profile(t0)[0]
    x_init = vehicle._init([x0, y0, swa / c.steering_ratio, v_init, 0.0, 0.0, 0.0], p)
    z = np.array(list(x_init) + [0.0, 0.0])
    fz_static = static_wheel_loads(p)
    keep_z, keep_swa = [], []
    nfev = 0
    stopped = None
    failure = None
    for k in range(n_pre + n_max):
        tk = t0 + k * DT
        if check:
            fz = wheel_loads(z, p)
            frac = float(np.min(fz / fz_static))
            beta = math.degrees(math.atan2(z[tv.IX_VY], z[tv.IX_VX]))
            if not np.all(np.isfinite(z)) or frac < MIN_WHEEL_LOAD or abs(beta) > MAX_BETA_DEG:
                raise SanityError(f"t = {tk:.2f} s: wheel load {frac:.3f} of static, side slip {beta:.2f} deg,"
                                  f" speed {z[tv.IX_VX] * 3.6:.1f} km/h,"
                                  f" yaw rate {math.degrees(z[tv.IX_YAW_RATE]):.2f} deg/s")
        if k >= n_pre:
            keep_z.append(z.copy())
            keep_swa.append(swa)
            if k == n_pre + n_max - 1 or (stop is not None and stop(tk, z)):
                stopped = tk
                break
        swa_next = float(driver(tk, z, swa))
        ramp = tv._Ramp(tk, DT, swa, swa_next)
        try:
            sol = solve_ivp(
                lambda tt, zz, ramp=ramp: vehicle._rhs(tt, zz, ramp, profile)[0],
                (tk, tk + DT), z, method=c.method, rtol=c.rtol, atol=c.atol, max_step=c.max_step,
            )
            message = None if sol.success else sol.message
        except (ArithmeticError, ValueError) as e:  # e.g. ZeroDivisionError in the tyre model
            message = f"{type(e).__name__}: {e}"
        if message is not None:
            if check or not keep_z:
                raise SanityError(f"test vehicle integration failed at t = {tk:.2f} s: {message}")
            failure = f"integration failed at t = {tk:.2f} s: {message}"
            break
        nfev += int(sol.nfev)
        z = sol.y[:, -1]
        swa = swa_next
    vehicle.last_nfev = nfev
    n = len(keep_z)
    t = np.arange(n) * DT
    Z = np.array(keep_z).T
    sw = np.array(keep_swa)
    ay = np.empty(n)
    ax = np.empty(n)
    for k in range(n):
        f, _, _ = vehicle._rhs(t[k], Z[:, k], lambda _t, s=sw[k]: s, profile)
        vx, vy, r = Z[tv.IX_VX, k], Z[tv.IX_VY, k], Z[tv.IX_YAW_RATE, k]
        ay[k] = f[tv.IX_VY] + vx * r
        ax[k] = f[tv.IX_VX] - r * vy
    loads = np.array([wheel_loads(Z[:, k], p) for k in range(n)]).T
    return {
        "time": t,
        "steering_wheel_angle": sw,
        "road_wheel_angle": Z[tv.IX_DELTA].copy(),
        "yaw_rate": Z[tv.IX_YAW_RATE].copy(),
        "lateral_acceleration": ay,
        "longitudinal_acceleration": ax,
        "speed": Z[tv.IX_VX].copy(),
        "side_slip_angle": np.arctan2(Z[tv.IX_VY], Z[tv.IX_VX]),
        "roll_angle": Z[tv.IX_ROLL].copy(),
        "x": Z[tv.IX_X].copy(),
        "y": Z[tv.IX_Y].copy(),
        "yaw": Z[tv.IX_YAW].copy(),
        "wheel_loads": loads,
        "wheel_load_min_frac": float(np.min(loads / fz_static[:, None])),
        "stopped": stopped,
        "failure": failure,
        "set_speed": np.array([profile(tt)[0] for tt in t]),
    }


# --- drivers -------------------------------------------------------------------------------------


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class CirclePath:
    """The driver's line: straight along y = y0 up to x = 0, then a right-hand circle (SAE: y to the
    right) of radius ``radius`` tangent to it at (0, y0), centre (0, y0 + radius)."""

    radius: float
    y0: float = 0.0

    @property
    def centre(self) -> tuple[float, float]:
        return 0.0, self.y0 + self.radius

    def error(self, x: float, y: float, on_circle: bool) -> tuple[float, float]:
        """Lateral offset of (x, y) from the line (m, + = left of the line, i.e. outside the circle;
        the car must steer right) and the line's heading there (rad, SAE yaw)."""
        if not on_circle:
            return self.y0 - y, 0.0
        cx, cy = self.centre
        dx, dy = x - cx, y - cy
        return math.hypot(dx, dy) - self.radius, math.atan2(dx, -dy)


class CircleDriver:
    """Closed-loop driver on the circle (a callable for ``drive``), adapted from the lane change's
    ``PreviewDriver`` (two-level preview controller after Donges 1978) by a slow trim.

    Every 10 ms at t_k, from the CG position (X, Y), yaw angle psi and speed vx:
        kappa = kappa_d(X + vx T_a)                         line curvature previewed: 0 on the
                                                            straight, 1/R on the circle
        e0, psi_d = offset from the line (+ = outside) and the line's heading at the CG
        L_p   = vx T_p
        e     = e0 + H L_p tan(psi_d - psi)                 lateral error predicted at the aim point
        K^   += e0 DT 2 G_c R / (T_p^2 vx^4 T_i)            the trim (on the circle only)
        delta = (G_a kappa (1 + (K + K^) vx^2) + G_c 2 e / L_p^2) L
        c_k   = i_s delta
    then, as in PreviewDriver, reaction delay, hand jitter and a first-order hand lag.  The trim
    is how a test driver learns the steering the circle needs: without it the proportional
    compensatory part leaves a path error that grows with the understeer the single-track K (= 0
    for this car) does not know.  It adapts the driver's understeer estimate K^ (scaled so that it
    acts like an integral of e0 with time constant T_i), so what was learnt carries over to the
    next, faster test speed.
    """

    def __init__(self, path: CirclePath, anticipation: float, preview: float, heading: float, gain_a: float,
                 gain_c: float, trim: float, delay_steps: int, hand_lag: float, jitter: np.ndarray, wheelbase: float,
                 understeer: float, steering_ratio: float, t0: float, dt: float = DT):
        self.path = path
        self.anticipation = anticipation
        self.preview = preview
        self.heading = heading
        self.gain_a = gain_a
        self.gain_c = gain_c
        self.trim_time = trim
        self.delay_steps = delay_steps
        self.alpha = math.exp(-dt / hand_lag)
        self.jitter = jitter
        self.wheelbase = wheelbase
        self.understeer = understeer
        self.ratio = steering_ratio
        self.t0 = t0
        self.dt = dt
        self.intended: list[float] = []
        self.initial = 0.0
        self.on_circle = False
        self.integral = 0.0

    def aim(self, x: float, y: float, yaw: float, vx: float) -> float:
        if not self.on_circle and x >= 0.0:
            self.on_circle = True
        kappa = 1.0 / self.path.radius if (self.on_circle or x + vx * self.anticipation >= 0.0) else 0.0
        e0, psi_d = self.path.error(x, y, self.on_circle)
        lp = vx * self.preview
        e = e0 + self.heading * lp * math.tan(_wrap(psi_d - yaw))
        if self.on_circle:  # the trim: learn the understeer (dK/dt so that it acts like int e0 dt / T_i)
            self.integral += (e0 * self.dt * 2.0 * self.gain_c * self.path.radius
                              / (self.preview**2 * vx**4 * self.trim_time))
        k = self.understeer + self.integral
        return self.ratio * self.wheelbase * (self.gain_a * kappa * (1.0 + k * vx * vx)
                                              + self.gain_c * 2.0 * e / (lp * lp))

    def __call__(self, tk: float, z: np.ndarray, swa: float) -> float:
        k = int(round((tk - self.t0) / self.dt))
        self.intended.append(self.aim(float(z[tv.IX_X]), float(z[tv.IX_Y]), float(z[tv.IX_YAW]), float(z[tv.IX_VX])))
        i = k - self.delay_steps
        target = (self.intended[i] if i >= 0 else self.intended[0]) + self.jitter[k]
        return self.alpha * swa + (1.0 - self.alpha) * target


class HoldDriver:
    """Method 2: straight (hand wheel at zero plus jitter) until t_in, a smooth (raised-cosine)
    steer-in to the held angle over T_in, then the angle held by hand with three slow corrections
    and the jitter.  Open loop: the car's state is ignored."""

    def __init__(self, angle: float, t_in: float, steer_in: float, wobble, jitter: np.ndarray, t0: float,
                 dt: float = DT):
        self.angle = angle
        self.t_in = t_in
        self.steer_in = steer_in
        self.wobble = wobble
        self.jitter = jitter
        self.t0 = t0
        self.dt = dt
        self.initial = 0.0

    def intended(self, t: float) -> float:
        s = tv._smooth_ramp(t - self.t_in, self.steer_in)
        w = sum(a * math.sin(2.0 * math.pi * f * t + ph) for a, f, ph in self.wobble)
        return self.angle * s + s * w

    def __call__(self, tk: float, z: np.ndarray, swa: float) -> float:
        k = int(round((tk - self.t0) / self.dt)) + 1  # the angle at t_k + DT
        return self.intended(tk + self.dt) + self.jitter[min(k, len(self.jitter) - 1)]


def _jitter(rng: np.random.Generator, n: int, std_deg: float) -> np.ndarray:
    """Band-limited hand jitter (rad): white noise through a 2nd-order Butterworth low-pass."""
    b, a = butter(2, JITTER_BANDWIDTH_HZ, fs=1.0 / DT)
    w = lfilter(b, a, rng.standard_normal(n + 200))[200:]
    return w * (math.radians(std_deg) / w.std())


# --- protocol values (noise-free test vehicle) -------------------------------------------------------


def single_track_constants(config=None) -> dict:
    config = config if config is not None else tv.TestVehicleConfig()
    st = tv.single_track_parameters(config)
    L = st["lf"] + st["lr"]
    K = st["m"] / L**2 * (st["lr"] / st["cf"] - st["lf"] / st["cr"])  # stability factor, s^2/m^2
    return {"st": st, "L": L, "K": K, "U": K * L, "i_s": st["steering_ratio"]}


def ay_end(ay_limit: float) -> float:
    """The last test speed's lateral acceleration: min(0.8 limit, AY_END_CAP) rounded down to AY_END_GRID."""
    return math.floor(min(0.8 * ay_limit, AY_END_CAP) / AY_END_GRID + 1e-9) * AY_END_GRID


def ramp_bias(vehicle: RampCruiseVehicle | None = None, swa_deg: float = 24.8, speed_kmh: float = 70.0) -> dict:
    """Why the runs use discrete test speeds: a continuous speed ramp is not steady for this car.

    Noise-free, hand wheel fixed at ``swa_deg``: the yaw rate at ``speed_kmh`` reached by a
    continuous speed ramp (``SpeedProfile`` from 50 km/h, RAMP_AY_RATE with RAMP_AX_MAX, and half
    of both), against the steady-state yaw rate at that speed (``test_vehicle.steady_state_response``);
    and, as a control, a slow hand-wheel ramp at constant speed that raises a_y as fast
    (0.72 deg/s at 70 km/h), which has no longitudinal acceleration."""
    vehicle = vehicle if vehicle is not None else RampCruiseVehicle()
    swa = math.radians(swa_deg)
    ss = tv.steady_state_response(swa, speed_kmh, vehicle, duration=10.0, ramp_time=3.0)
    res = {"steady_yaw_rate": ss["yaw_rate"], "steady_ay": ss["lateral_acceleration"], "ramps": []}
    for scale in (1.0, 0.5):
        prof = SpeedProfile(50.0 / 3.6, 3.0, RAMP_AY_RATE * scale, RAMP_AX_MAX * scale, RADIUS, -3.0, 200.0)
        drv = HoldDriver(swa, -10.0, 0.5, (), np.zeros(30000), -1.0)
        drv.initial = swa
        out = drive(vehicle, drv, prof, 190.0, stop=lambda t, z: z[tv.IX_VX] * 3.6 >= speed_kmh)
        res["ramps"].append({"scale": scale, "ax": float(out["longitudinal_acceleration"][-1]),
                             "yaw_rate": float(out["yaw_rate"][-1]), "ay": float(out["lateral_acceleration"][-1]),
                             "speed_kmh": float(out["speed"][-1] * 3.6)})
    rate = math.radians(0.72)

    class Sweep:
        initial = swa - 10.0 * rate

        def __call__(self, tk, z, s):
            return swa - 10.0 * rate + rate * (tk + DT)

    const = SpeedProfile(speed_kmh / 3.6, math.inf, 0.0, 0.0, RADIUS, -3.0, 21.0)
    out = drive(vehicle, Sweep(), const, 20.0, stop=lambda t, z: t >= 10.0 - 1e-9)
    res["swa_ramp"] = {"yaw_rate": float(out["yaw_rate"][-1]), "ay": float(out["lateral_acceleration"][-1])}
    return res


def probe_limit(vehicle: RampCruiseVehicle | None = None, radius: float = RADIUS, ay_rate: float = RAMP_AY_RATE,
                verbose: bool = False) -> dict:
    """The test vehicle's limit on the circle: method 1, noise-free, run until the model breaks.

    The nominal driver (mid-range values, no jitter) drives the circle with a continuous speed
    ramp (``SpeedProfile``, RAMP_AY_RATE, RAMP_AX_MAX) and the sanity checks off, until the
    integration fails or the car leaves the circle by more than 3 m.  (What happens, see the
    README: the hand-wheel angle needed grows without bound as the front tyres saturate, the inner
    wheels unload, and once an inner wheel's load crosses zero the multibody model diverges -- the
    tyre model has no lift-off, the negative load pulls the wheel down -- within about a second,
    until the tyre model divides by zero.)
    Returned: ``ay_limit``, the largest lateral acceleration (mean over 1 s) reached while every
    wheel kept at least MIN_WHEEL_LOAD of its static load (the model's trusted region); where the
    sanity limits were first left; where a wheel load first crossed zero; how the run ended; and a
    table (every 5 s) of time, speed, lateral acceleration, hand-wheel angle, radial error, side
    slip and the smallest wheel load (fraction of static).
    """
    vehicle = vehicle if vehicle is not None else RampCruiseVehicle()
    cst = single_track_constants(vehicle.config)
    p = vehicle.p
    fz_static = static_wheel_loads(p)
    t_max = 200.0
    settle = vehicle.config.settle_time
    prof = SpeedProfile(V0_KMH / 3.6, 5.0, ay_rate, RAMP_AX_MAX, radius, -settle - 1.0, t_max + 1.0)
    path = CirclePath(radius)
    driver = CircleDriver(path, 0.33, 1.0, 1.0, 1.03, 0.85, 8.0, 15, 0.10,
                          np.zeros(int(round((t_max + settle) / DT)) + 10), cst["L"], cst["K"], cst["i_s"], -settle)
    info = {}

    def stop(tk, z):
        frac = float(np.min(wheel_loads(z, p) / fz_static))
        e0, _ = path.error(float(z[tv.IX_X]), float(z[tv.IX_Y]), True)
        beta = math.degrees(math.atan2(z[tv.IX_VY], z[tv.IX_VX]))
        state = {"t": tk, "ay": float(z[tv.IX_VX] * z[tv.IX_YAW_RATE]), "wheel_load_frac": frac, "beta_deg": beta,
                 "speed_kmh": float(z[tv.IX_VX] * 3.6),
                 "swa_deg": math.degrees(driver.intended[-1]) if driver.intended else 0.0}
        if "sanity" not in info and (frac < MIN_WHEEL_LOAD or abs(beta) > MAX_BETA_DEG):
            info["sanity"] = state
        if "lift" not in info and frac < 0.0:
            info["lift"] = state
        return tk > 10.0 and e0 > 3.0

    out = drive(vehicle, driver, prof, t_max, stop=stop, check=False)
    t = out["time"]
    cx, cy = path.centre
    e0 = np.hypot(out["x"] - cx, out["y"] - cy) - radius
    ay = out["lateral_acceleration"]
    frac = np.min(out["wheel_loads"] / fz_static[:, None], axis=0)
    n_w = int(round(1.0 / DT))
    best, t_best = 0.0, 0.0
    for k in range(0, len(t) - n_w + 1, n_w // 10):
        sl = slice(k, k + n_w)
        m = float(ay[sl].mean())
        if t[k] > 10.0 and np.all(frac[sl] >= MIN_WHEEL_LOAD) and m > best:
            best, t_best = m, float(t[k] + 0.5)
    kb = int(round(t_best / DT))
    # the largest 1 s mean that ends at least 1 s before a wheel load crosses zero: how far the car
    # stays quasi-steady (the divergence starts a fraction of a second before the crossing)
    t_lift = info["lift"]["t"] if "lift" in info else math.inf
    steady_max = 0.0
    for k in range(0, len(t) - n_w + 1, n_w // 10):
        if t[k] > 10.0 and t[k + n_w - 1] <= t_lift - 1.0:
            steady_max = max(steady_max, float(ay[k: k + n_w].mean()))
    ended = out["failure"] or ("left the circle (3 m outside)" if out["stopped"] is not None and out["stopped"] < t_max
                               else "end of time")
    table = [(float(t[k]), float(out["speed"][k] * 3.6), float(ay[k]), math.degrees(out["steering_wheel_angle"][k]),
              float(e0[k]), math.degrees(out["side_slip_angle"][k]), float(frac[k]))
             for k in range(0, len(t), int(round(5.0 / DT)))]
    res = {"ay_limit": best, "t_limit": t_best, "ay_steady_max": steady_max,
           "speed_limit_kmh": float(out["speed"][kb] * 3.6),
           "swa_limit_deg": math.degrees(out["steering_wheel_angle"][kb]), "e0_limit": float(e0[kb]),
           "t_end": float(t[-1]), "ended": ended, "sanity": info.get("sanity"), "lift": info.get("lift"),
           "table": table}
    if verbose:
        print(f"probe on R = {radius:g} m: limit {best:.3f} m/s^2"
              f" (1 s mean, every wheel load >= {MIN_WHEEL_LOAD:g} of static)"
              f" at t = {t_best:.1f} s, {res['speed_limit_kmh']:.1f} km/h, SWA {res['swa_limit_deg']:.1f} deg,"
              f" radial error {res['e0_limit']:+.2f} m; quasi-steady up to {steady_max:.2f} m/s^2;"
              f" run ended at t = {t[-1]:.2f} s: {ended}",
              flush=True)
        for key, what in (("sanity", f"a wheel load below {MIN_WHEEL_LOAD:g} of static"
                                     f" or |side slip| > {MAX_BETA_DEG:g} deg"),
                          ("lift", "a wheel load below zero (lift-off; the model diverges from here)")):
            s = res[key]
            if s:
                print(f"  first {what}: t = {s['t']:.2f} s, {s['speed_kmh']:.1f} km/h, ay {s['ay']:.2f} m/s^2,"
                      f" wheel load {s['wheel_load_frac']:.3f}, side slip {s['beta_deg']:.2f} deg", flush=True)
    return res


def hold_angle(vehicle: RampCruiseVehicle | None = None, radius: float = RADIUS, speed_kmh: float = V0_KMH) -> dict:
    """Method 2's protocol angle: the hand-wheel angle (rad, rounded to SWA_ROUND_DEG) at which the
    noise-free test vehicle circles with ``radius`` at ``speed_kmh``; found like the sweep's
    amplitude, by steady-state runs corrected by the measured curvature."""
    vehicle = vehicle if vehicle is not None else RampCruiseVehicle()
    cst = single_track_constants(vehicle.config)
    swa = cst["i_s"] * cst["L"] / radius  # Ackermann first guess
    history = []
    for _ in range(6):
        r = tv.steady_state_response(swa, speed_kmh, vehicle, duration=8.0)
        R = r["speed"] / r["yaw_rate"]
        history.append((math.degrees(swa), R))
        if abs(R / radius - 1.0) < 1e-4:
            break
        swa *= R / radius
    deg = round(math.degrees(swa) / SWA_ROUND_DEG) * SWA_ROUND_DEG
    r = tv.steady_state_response(math.radians(deg), speed_kmh, vehicle, duration=8.0)
    return {"swa_deg": deg, "radius": r["speed"] / r["yaw_rate"], "iterations": history}
# --- runs ----------------------------------------------------------------------------------------

T_MAX = 260.0  # s, the longest run the jitter and the profile are made for (runs stop earlier)
JITTER_STRAIGHT = 0.25  # fraction of the jitter on the straight until 1 s before the entry


def draw_run(seed: int, method: int, run: int) -> tuple[dict, np.random.Generator]:
    """The drawn conditions of one run, and the generator positioned for the jitter and noise."""
    rng = np.random.default_rng([seed, method, run])
    u = rng.uniform
    cond = {
        "v0_kmh": u(*V0_SET_KMH),
        "straight": u(*STRAIGHT_S),
        "hold": u(*HOLD_S),
        "trans_acc": u(*TRANS_ACC),
        "settle": u(*SETTLE_S),
        "level_hold": u(*LEVEL_HOLD_S),
        "jitter_deg": u(*JITTER_DEG),
    }
    if method == 1:
        cond.update({
            "line_offset": u(*LINE_OFFSET),
            "anticipation": u(*ANTICIPATION_S),
            "gain_a": u(*GAIN_A),
            "preview": u(*PREVIEW_S),
            "gain_c": u(*GAIN_C),
            "heading": u(*HEADING),
            "trim": u(*TRIM_S),
            "delay": u(*DELAY_S),
            "hand_lag": u(*HAND_LAG_S),
        })
    else:
        cond.update({
            "steer_in": u(*STEER_IN_S),
            "swa_err_deg": u(*SWA_SET_ERR_DEG),
            "wobble": tuple((math.radians(u(*HOLD_WOBBLE_DEG)), u(*HOLD_WOBBLE_HZ), u(0.0, 2.0 * math.pi))
                            for _ in range(3)),
        })
    cond["offset"] = {k: rng.normal(0.0, OFFSET[k]) for k in COLUMNS[1:]}
    return cond, rng


def simulate_run(vehicle: RampCruiseVehicle, method: int, cond: dict, rng: np.random.Generator, protocol: dict) -> dict:
    """Drive one run (100 Hz), then sample the sensors at 50 Hz."""
    c = vehicle.config
    cst = single_track_constants(c)
    settle = c.settle_time
    n_pre = int(round(settle / DT))
    n_max = int(round(T_MAX / DT)) + 1
    v0 = cond["v0_kmh"] / 3.6
    t_entry = cond["straight"]
    t_ramp = t_entry + (cond["steer_in"] if method == 2 else 0.0) + cond["hold"]  # end of the first hold
    prof = StepSpeedProfile(v0)
    engineer = LevelEngineer(prof, t_ramp, protocol["ay_end"], cond["trans_acc"], cond["settle"], cond["level_hold"])
    jitter = _jitter(rng, n_pre + n_max + 10, cond["jitter_deg"])
    tj = (np.arange(len(jitter)) - n_pre) * DT
    jitter *= JITTER_STRAIGHT + (1.0 - JITTER_STRAIGHT) * np.clip(tj - t_entry + 1.0, 0.0, 1.0)
    ay_end = protocol["ay_end"]
    if method == 1:
        off = cond["line_offset"]
        path = CirclePath(RADIUS + off, -off)
        driver = CircleDriver(path, cond["anticipation"], cond["preview"], cond["heading"], cond["gain_a"],
                              cond["gain_c"], cond["trim"], int(round(cond["delay"] / DT)), cond["hand_lag"], jitter,
                              cst["L"], cst["K"], c.steering_ratio, -n_pre * DT)
        out = drive(vehicle, driver, prof, T_MAX, stop=engineer, x0=-v0 * (t_entry + settle), y0=-off)
    else:
        angle = math.radians(protocol["swa_hold_deg"] + cond["swa_err_deg"])
        driver = HoldDriver(angle, t_entry, cond["steer_in"], cond["wobble"], jitter, -n_pre * DT)
        out = drive(vehicle, driver, prof, T_MAX, stop=engineer)
    if out["stopped"] is None or out["stopped"] >= T_MAX - 1e-9:
        raise SanityError(f"run did not reach its last test speed (a_y = {ay_end} m/s^2) within {T_MAX} s")
    true = {
        "SWA": np.degrees(out["steering_wheel_angle"]),
        "YawRate": np.degrees(out["yaw_rate"]),
        "Ay": out["lateral_acceleration"],
        "vx": out["speed"] * 3.6,
        "Beta": np.degrees(out["side_slip_angle"]),
        "Roll": np.degrees(out["roll_angle"]),
        "Ax": out["longitudinal_acceleration"],
    }
    sel = slice(0, None, DECIMATE)
    t = out["time"][sel]
    true_d = {k: v[sel] for k, v in true.items()}
    meas = {k: true_d[k] + cond["offset"][k] + rng.normal(0.0, NOISE[k], len(t)) for k in COLUMNS[1:]}
    return {"t": t, "true": true_d, "meas": meas, "out": out, "t_entry": t_entry, "t_ramp": t_ramp,
            "profile": prof, "levels": engineer.levels, "path": path if method == 1 else None}


def write_csv(path: Path, t: np.ndarray, meas: dict) -> None:
    cols = [t] + [meas[k] for k in COLUMNS[1:]]
    lines = [",".join(COLUMNS)]
    for row in zip(*cols, strict=True):
        lines.append(",".join(step._fmt(f, v) for f, v in zip(FORMATS, row, strict=True)))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8", newline="\n")


# --- characteristic values -----------------------------------------------------------------------


def _slope(x: np.ndarray, y: np.ndarray, lo: float, hi: float) -> float:
    sel = (x >= lo) & (x <= hi)
    if int(sel.sum()) < 3:
        return math.nan
    return float(np.polyfit(x[sel], y[sel], 1)[0])


def steady_segments(t: np.ndarray, vx_kmh: np.ndarray, t_from: float) -> list[tuple[int, int]]:
    """Index ranges [i0, i1) of the constant-speed segments of a run with discrete test speeds.

    dv/dt is the slope of a least-squares line through vx over 2 s (centred); a sample is steady
    when |dv/dt| < STEADY_ACC.  Runs of steady samples from t_from on that last at least
    STEADY_MIN_S are the segments.  (The measured vx is enough: at 25 Hz its noise gives a slope
    noise of about 0.01 m/s^2, the speed changes between test speeds peak at 0.24-0.8 m/s^2.)"""
    dt = float(t[1] - t[0])
    n = int(round(2.0 / dt)) | 1  # odd window, 2 s
    j = np.arange(n) - (n - 1) / 2.0
    w = j / (np.sum(j * j) * dt)
    v = np.asarray(vx_kmh, dtype=float) / 3.6
    slope = np.full(len(v), np.inf)
    h = (n - 1) // 2
    slope[h: len(v) - h] = np.convolve(v, w[::-1], mode="valid")
    ok = (np.abs(slope) < STEADY_ACC) & (t >= t_from)
    segs = []
    k = 0
    while k < len(ok):
        if ok[k]:
            k1 = k
            while k1 < len(ok) and ok[k1]:
                k1 += 1
            if (k1 - k) * dt >= STEADY_MIN_S - 1e-9:
                segs.append((k, k1))
            k = k1
        else:
            k += 1
    return segs


def characteristic_values(t: np.ndarray, sig: dict, t_zero_end: float, t_from: float, wheelbase: float,
                          ratio: float, zero: bool = True) -> dict:
    """ISO 4138 characteristic values of one run with discrete test speeds (the memo's definitions).

    sig: the file's columns (deg, deg/s, m/s^2, km/h, deg, deg, m/s^2).
    1. Offsets: with ``zero``, the means over the straight driving t <= t_zero_end are subtracted
       from SWA, YawRate, Ay, Beta, Roll, Ax (the zero reference a test engineer takes).
    2. Steady-state points: the constant-speed segments from t_from on (``steady_segments``); the
       mean over the last POINT_S seconds of each is one point.
    3. Per point: path curvature rho = r / v, understeer angle delta_U = SWA / i_s - L rho (rad,
       road wheel: the steer angle beyond the Ackermann angle L/R).
    4. Gradients with respect to a_y, least-squares lines over the points with a_y in AY_LINEAR
       (the linear range) and, locally, over a_y +- LOCAL_BAND around each of AY_LOCAL:
       steering-wheel angle gradient dSWA/da_y (deg/(m/s^2)), understeer gradient
       U = d delta_U / d a_y (deg/(m/s^2) road wheel), side slip gradient d beta/d a_y, roll
       gradient d phi/d a_y; U_swa = (dSWA/da_y) / i_s (= U on a constant radius, without the
       measured curvature).
    5. Steady yaw-rate gain r / SWA (1/s) at V_GAIN_KMH (linear interpolation between the points
       in speed), characteristic speed v_char = sqrt(L / U) with U in rad/(m/s^2) (inf if U <= 0;
       for U < 0 the critical speed sqrt(-L / U) is returned as v_crit_kmh).
    """
    t = np.asarray(t, dtype=float)
    sig = {k: np.asarray(v, dtype=float) for k, v in sig.items()}
    zmask = t <= t_zero_end
    offsets = {k: (float(sig[k][zmask].mean()) if zero else 0.0)
               for k in ("SWA", "YawRate", "Ay", "Beta", "Roll", "Ax")}
    cor = {k: sig[k] - offsets.get(k, 0.0) for k in sig}
    segs = steady_segments(t, cor["vx"], t_from)
    n_p = int(round(POINT_S / (t[1] - t[0])))
    P = {k: np.array([v[max(i0, i1 - n_p): i1].mean() for i0, i1 in segs]) for k, v in cor.items()}
    ay = P["Ay"]
    v = P["vx"] / 3.6
    r = np.radians(P["YawRate"])
    swa = np.radians(P["SWA"])
    rho = r / v
    du_deg = np.degrees(swa / ratio - wheelbase * rho)
    lo, hi = AY_LINEAR
    U = _slope(ay, du_deg, lo, hi)
    res = {
        "offsets": offsets,
        "segments": [(float(t[i0]), float(t[i1 - 1])) for i0, i1 in segs],
        "points": {"ay": ay, "SWA": P["SWA"], "vx": P["vx"], "YawRate": P["YawRate"], "Beta": P["Beta"],
                   "Roll": P["Roll"], "delta_U_deg": du_deg},
        "n_points": len(segs),
        "ay_max": float(ay.max()),
        "swa_grad": _slope(ay, P["SWA"], lo, hi),
        "U": U,
        "beta_grad": _slope(ay, P["Beta"], lo, hi),
        "roll_grad": _slope(ay, P["Roll"], lo, hi),
        "swa_grad_local": {a: _slope(ay, P["SWA"], a - LOCAL_BAND, a + LOCAL_BAND) for a in AY_LOCAL},
        "U_local": {a: _slope(ay, du_deg, a - LOCAL_BAND, a + LOCAL_BAND) for a in AY_LOCAL},
    }
    res["U_swa"] = res["swa_grad"] / ratio
    order = np.argsort(P["vx"])
    res["yaw_gain"] = float(np.interp(V_GAIN_KMH, P["vx"][order], (r / swa)[order], left=math.nan, right=math.nan))
    u_rad = math.radians(U)
    res["v_char_kmh"] = math.sqrt(wheelbase / u_rad) * 3.6 if u_rad > 0 else math.inf
    res["v_crit_kmh"] = math.sqrt(-wheelbase / u_rad) * 3.6 if u_rad < 0 else math.inf
    return res


def single_track_values(config=None, speed_kmh: float = V_GAIN_KMH) -> dict:
    """The same characteristic values from the linear single-track model (no fitting to runs).

    delta = L/R + U a_y with U = K L = m/L (lr/cf - lf/cr) (rad/(m/s^2)); so dSWA/da_y = i_s U on a
    constant radius; beta = lr/R - m lf a_y / (L cr), so d beta/d a_y = -m lf / (L cr) on a constant
    radius (and at constant curvature); r/SWA = v / (i_s L (1 + K v^2)); v_char = sqrt(1/K).
    No roll in the single-track model."""
    cst = single_track_constants(config)
    st, L, K, i_s = cst["st"], cst["L"], cst["K"], cst["i_s"]
    v = speed_kmh / 3.6
    return {
        "K": K,
        "U": math.degrees(cst["U"]),
        "swa_grad": math.degrees(i_s * cst["U"]),
        "beta_grad": math.degrees(-st["m"] * st["lf"] / (L * st["cr"])),
        "roll_grad": math.nan,
        "yaw_gain": v / (i_s * L * (1.0 + K * v * v)),
        "v_char_kmh": math.sqrt(1.0 / K) * 3.6 if K > 0 else math.inf,
        "v_crit_kmh": math.sqrt(-1.0 / K) * 3.6 if K < 0 else math.inf,
    }


def summarize(name: str, method: int, res: dict, cond: dict, protocol: dict) -> dict:
    t, meas, true, out = res["t"], res["meas"], res["true"], res["out"]
    cst = single_track_constants()
    t_zero = res["t_entry"] - 0.5
    t_from = res["t_ramp"] - cond["hold"] + 2.0  # 2 s after the entry (method 1) or the steer-in (method 2)
    levels = res["levels"]
    tt = out["time"]
    ax_hold = []
    for lv in levels:
        m = (tt >= lv["t0"] - 1e-9) & (tt < lv["t1"] - 1e-9)
        ax_hold.append(float(np.abs(out["longitudinal_acceleration"][m] + out["yaw_rate"][m] * out["speed"][m]
                                    * np.tan(out["side_slip_angle"][m])).max()))
    reached = [lv["ay"] for lv in levels]
    row = {
        "run": name,
        "method": method,
        "v0_set_kmh": cond["v0_kmh"],
        "straight": cond["straight"],
        "t_ramp": res["t_ramp"],
        "t_end": float(t[-1]),
        "trans_acc": cond["trans_acc"],
        "settle": cond["settle"],
        "level_hold": cond["level_hold"],
        "levels": levels,
        "n_levels": len(levels),
        "ay_first": reached[0],
        "ay_last": reached[-1],
        "ay_step_max": float(np.max(np.diff(reached))),
        "dvdt_hold_max": max(ax_hold),
        "speed_end_kmh": float(true["vx"][-1]),
        "ay_end_true": float(out["lateral_acceleration"][-1]),
        "wheel_load_min": out["wheel_load_min_frac"],
        "beta_extreme": float(true["Beta"][np.argmax(np.abs(true["Beta"]))]),
        "samples": len(t),
        "cv": characteristic_values(t, meas, t_zero, t_from, cst["L"], cst["i_s"]),
        "cv_true": characteristic_values(t, true, t_zero, t_from, cst["L"], cst["i_s"], zero=False),
    }
    for key in ("cv", "cv_true"):
        if row[key]["n_points"] != len(levels):
            raise RuntimeError(f"{name}: {row[key]['n_points']} steady segments found in the {key} signals,"
                               f" {len(levels)} test speeds driven")
    on = tt >= res["t_entry"] + 3.0
    if method == 1:
        cx, cy = res["path"].centre
        e_paint = np.hypot(out["x"] - cx, out["y"] - cy) - RADIUS  # to the painted circle
        e_line = e_paint - cond["line_offset"]  # to the driver's own line
        row.update({
            "line_offset": cond["line_offset"],
            "e_paint_mean": float(e_paint[on].mean()),
            "e_paint_min": float(e_paint[on].min()),
            "e_paint_max": float(e_paint[on].max()),
            "e_line_rms": float(np.sqrt(np.mean(e_line[on] ** 2))),
            "anticipation": cond["anticipation"], "gain_a": cond["gain_a"], "preview": cond["preview"],
            "gain_c": cond["gain_c"], "heading": cond["heading"], "trim": cond["trim"],
            "delay": int(round(cond["delay"] / DT)) * DT, "hand_lag": cond["hand_lag"],
        })
    else:
        hold = (tt >= res["t_ramp"] - 0.5 * cond["hold"]) & (tt < res["t_ramp"])
        R = out["speed"] / out["yaw_rate"]
        row.update({
            "swa_hold_true": float(np.degrees(out["steering_wheel_angle"][hold]).mean()),
            "swa_err_deg": cond["swa_err_deg"],
            "steer_in": cond["steer_in"],
            "radius_start": float(R[hold].mean()),
            "radius_end": float(out["speed"][-1] ** 2 / out["lateral_acceleration"][-1]),
        })
    row["jitter_deg"] = cond["jitter_deg"]
    return row


# --- README --------------------------------------------------------------------------------------


def _f(v: float, fmt: str) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "--"
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    return step._fmt(fmt, v)


def _para(text: str, first: str = "", rest: str = "") -> str:
    """A README paragraph, wrapped at 100 characters."""
    return textwrap.fill(" ".join(text.split()), width=100, initial_indent=first, subsequent_indent=rest,
                         break_on_hyphens=False, break_long_words=False)


def _deficit(rb: dict, case: dict) -> float:
    """Per cent by which a ramp's yaw rate falls short of the steady state (``ramp_bias``)."""
    return 100.0 * (1.0 - case["yaw_rate"] / rb["steady_yaw_rate"])


def _rng(rows: list[dict], which: str, key: str) -> str:
    v = [r[which][key] for r in rows]
    return f"{min(v):.4f}-{max(v):.4f}"


def _cv_cells(cv: dict, method: int) -> list[str]:
    return [
        _f(cv["swa_grad"], "%.3f") if method == 1 else "(held)",
        _f(cv["U_swa"], "%.4f") if method == 1 else "--",
        _f(cv["U"], "%.4f"),
        " / ".join(_f(cv["U_local"][a], "%.3f") for a in AY_LOCAL),
        _f(cv["beta_grad"], "%.3f"),
        _f(cv["roll_grad"], "%.3f"),
        _f(cv["yaw_gain"], "%.4f"),
        _f(cv["v_char_kmh"], "%.0f"),
    ]


def readme(seed: int, rows: dict, protocol: dict, config, p) -> str:
    probe = protocol["probe"]
    hold = protocol["hold"]
    rb = protocol["ramp_bias"]
    st = single_track_values(config)
    cst = single_track_constants(config)
    n1, n2 = len(rows[1]), len(rows[2])
    lift = probe["lift"]
    sanity = probe["sanity"]
    lines = [
        "# data/steady_state_circular -- synthetic ISO 4138 steady-state circular measurements",
        "",
        "**These data are synthetic.** They stand in for repeated test-track runs of ISO 4138",
        "(steady-state circular driving behaviour, open-loop test methods), two methods, each with",
        "discrete test speeds (steady holds), right-hand turns.  Do not edit by hand;",
        "regenerate with",
        "",
        "```",
        f".venv/bin/python examples/generate_steady_state_circular.py --seed {seed} --runs {n1}",
        "```",
        "",
        "(needs the optional dependency group `generate`: commonroad-vehicle-models; written with",
        f"version {step._vehiclemodels_version()}).  Deterministic: run *r* of method *m* (1 constant radius,",
        f"2 constant steering-wheel angle) draws from `numpy.random.default_rng([{seed}, m, r])`; two runs of",
        "the generator give byte-identical files.",
        "",
        "| directory | ISO 4138 method | runs |",
        "|---|---|---|",
        f"| `constant_radius/` | method 1, constant radius, {RADIUS:g} m, closed-loop driver, discrete test speeds"
        f" | {n1} |",
        f"| `constant_steer/` | method 2, constant steering-wheel angle, {hold['swa_deg']:.1f} deg held,"
        f" discrete test speeds | {n2} |",
        "",
        "## Protocol",
        "",
        f"- **Radius {RADIUS:g} m** (method 1), and method 2's angle chosen for {RADIUS:g} m at {V0_KMH:g} km/h."
        "  ISO 4138 is",
        "  usually quoted with 100 m as the preferred radius and smaller ones (down to about 40 m) allowed;",
        "  the standard's text was not at hand to check this.  100 m also suits the car: the last test",
        "  speed is reached at about 100 km/h (about 110 km/h in method 2), and the Ackermann angle stays",
        "  small (1.37 deg at the road wheel), so the understeer part of the steering is not buried under it.",
        _para(
            "**Discrete test speeds** (ISO 4138 8.4.2.2 and 8.5.2.2), not the continuous speed increase"
            " (8.4.2.3, 8.5.2.3) most test teams drive.  The continuous variant was tried first and rejected"
            " for this car (`ramp_bias`, computed at every generation): with the hand wheel fixed at"
            f" {hold['swa_deg']:.1f} deg, reaching 70 km/h in a speed ramp (v^2/{RADIUS:g} m rising at"
            f" {RAMP_AY_RATE:g} m/s^3, a_x <= {RAMP_AX_MAX:g} m/s^2, a_x = {rb['ramps'][0]['ax']:.2f} m/s^2 there)"
            f" gives a yaw rate {_deficit(rb, rb['ramps'][0]):.1f} % below the steady state at that speed, and"
            f" {_deficit(rb, rb['ramps'][1]):.1f} % at half the ramp rate (a_x = {rb['ramps'][1]['ax']:.2f}"
            " m/s^2); a hand-wheel ramp at constant speed that raises a_y just as fast (0.72 deg/s) gives only"
            f" {_deficit(rb, rb['swa_ramp']):.1f} %.  So it is not lag: it is the longitudinal acceleration,"
            " front-wheel-drive traction understeer.  On the 100 m circle those few per cent of the Ackermann angle"
            " are a quarter of the understeer angle at 3.5 m/s^2, and a first version of these data, driven with"
            " that ramp, gave an understeer gradient of 0.034-0.035 deg/(m/s^2) noise-free, a third more than the"
            " holds give (below); a ramp slow enough to avoid it (a_x of a few hundredths of m/s^2) would take ten"
            " minutes a run.  At a steady test speed |dv/dt| stays below"
            f" {max(r['dvdt_hold_max'] for rr in rows.values() for r in rr):.3f} m/s^2 (all holds,"
            " noise-free).", "- ", "  "),
        f"- **Test speeds:** the first is the initial speed, U{V0_SET_KMH} km/h (a_y about 0.3 m/s^2), held",
        f"  U{HOLD_S} s after the entry (method 1) or the steer-in (method 2); then targets {AY_STEP:g},"
        f" {2 * AY_STEP:g}, ...",
        "  m/s^2 and the last test speed (ISO 4138:2021 8.3: increments of a_y no larger than 0.5 m/s^2;",
        f"  {AY_STEP:g} leaves room for the engineer's speed choice).",
        "  The engineer (`LevelEngineer`) reads the noise-free mean of vx r over each hold and sets the next",
        f"  speed from it: v^2 = aim R(v^2), aim = min(target, reading + {AY_STEP:g}), R = v^2/a_y extrapolated",
        "  linearly in v^2 from the last three holds (method 2's circle widens with speed).  Speed change:",
        f"  raised cosine in speed with peak acceleration U{TRANS_ACC} m/s^2 up to a target of 3 m/s^2, times",
        "  max(0.4, 1 - 0.15 (target - 3)) above (near the limit a brisk change pushes the car wide and",
        f"  the closed loop takes seconds to settle); then U{SETTLE_S} s to settle (+ 0.4 s per m/s^2 of target",
        f"  above 3) and U{LEVEL_HOLD_S} s held.  The cruise control follows the set speed with its",
        "  derivative as feedforward.",
        f"- **Last test speed: a_y = {protocol['ay_end']:.1f} m/s^2**, the lower of 0.8 x the test vehicle's limit"
        " on the",
        f"  circle ({probe['ay_limit']:.2f} m/s^2, see below) and {AY_END_CAP:g} m/s^2, rounded down to"
        f" {AY_END_GRID:g} m/s^2.  The run",
        "  ends with its hold.",
        "",
        "## Limit and numerical sanity of the multibody model",
        "",
        _para(
            "`probe_limit` drives method 1 noise-free with the nominal driver and a continuous speed ramp"
            f" ({RAMP_AY_RATE:g} m/s^3, a_x <= {RAMP_AX_MAX:g} m/s^2) and no stop, until the model breaks."
            f"  **The limit used here is the largest 1 s mean of a_y with every wheel load >= {MIN_WHEEL_LOAD:g}"
            f" of its static value: {probe['ay_limit']:.2f} m/s^2** (t = {probe['t_limit']:.1f} s,"
            f" {probe['speed_limit_kmh']:.1f} km/h, hand-wheel angle {probe['swa_limit_deg']:.1f} deg and climbing"
            f" steeply, radial error {probe['e0_limit']:+.2f} m: the front tyres saturate and the driver can no longer"
            " keep the car on the line); beyond it the inner wheels are nearly unloaded and the model is outside the"
            " region trusted here.  The car stays quasi-steady a little further, to"
            f" {probe['ay_steady_max']:.2f} m/s^2 (largest 1 s mean ending 1 s before a wheel load reaches zero).  "
            + (f"The smallest wheel load (inner rear) falls below {MIN_WHEEL_LOAD:g} of static at"
               f" {sanity['ay']:.2f} m/s^2 ({sanity['speed_kmh']:.1f} km/h, t = {sanity['t']:.2f} s)"
               if sanity else "")
            + (f" and crosses zero at t = {lift['t']:.2f} s ({lift['ay']:.2f} m/s^2, {lift['speed_kmh']:.1f} km/h)."
               "  From there the model diverges: the tyre model has no lift-off, so a negative load pulls the wheel"
               " down, roll and lateral acceleration run away within about a second, and the integration ends with"
               f" {probe['ended'].split(': ', 1)[-1]} (t = {probe['t_end']:.2f} s)." if lift else ".")
            + f"  Every written run is checked every 10 ms (wheel loads >= {MIN_WHEEL_LOAD:g} of static,"
            f" |side slip| <= {MAX_BETA_DEG:g} deg, finite state) and ends at {protocol['ay_end']:.1f} m/s^2, where"
            " the smallest wheel load is still"
            f" {min(r['wheel_load_min'] for rr in rows.values() for r in rr):.2f} of static (all runs)."),
        "",
        "Probe (noise-free, every 5 s up to the divergence):",
        "",
        "| t s | speed km/h | a_y m/s^2 | SWA deg | radial error m | side slip deg | smallest wheel load / static |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in probe["table"]:
        if row[0] < 5.0:
            continue
        lines.append("| " + " | ".join([f"{row[0]:.0f}", f"{row[1]:.1f}", f"{row[2]:.2f}", f"{row[3]:.2f}",
                                         f"{row[4]:+.3f}", f"{row[5]:+.2f}", f"{row[6]:.3f}"]) + " |")
    lines += [
        "",
        "## Test vehicle, drivers, sensors",
        "",
        "- Vehicle: the step-steer example's test vehicle, vehiclemodels multibody model (29 states),",
        f"  parameter set {config.vehicle_id} (Ford Escort), lateral tyre offsets p_hy1 = p_vy1 = 0, steering ratio",
        f"  {config.steering_ratio:g}:1, 8 Hz steering servo, PI cruise control (`examples/test_vehicle.py`,",
        "  `docs/example.md`).  The cruise control follows the protocol's set speed with its derivative as",
        "  feedforward (`RampCruiseVehicle`; test_vehicle.py itself is unchanged).  Integrated every 10 ms",
        "  (`drive`, as `test_vehicle.simulate_closed_loop`, RK45, rtol 1e-6, max_step 5 ms), 1 s of",
        "  settling before t = 0.  Signs: SAE J670 (x forward, y right, z down), right-hand turns, so",
        "  SWA, YawRate and Ay are positive in the turn; the side slip is positive at low speed",
        "  (lr/R = 0.85 deg) and turns negative as the speed rises; the roll angle is negative (the body",
        "  rolls to the outside, left side down).",
        f"- Every file starts with straight driving at the initial speed, U{STRAIGHT_S} s: the zero reference",
        "  for the sensor offsets.",
        "- Method 1 driver (closed loop, sampled every 10 ms): the lane change's two-level preview driver",
        "  (examples/generate_lane_change.py, after Donges 1978) on a line that is straight up to x = 0 and",
        f"  then a right-hand circle, the driver's own line U{LINE_OFFSET} m outside the painted {RADIUS:g} m circle:",
        "  `delta = (G_a kappa_d (1 + (K + K^) vx^2) + G_c 2 e / L_p^2) L`, kappa_d the line's curvature read",
        "  vx T_a ahead, e = e0 + H L_p tan(psi_d - psi) the lateral error predicted at the aim point",
        "  L_p = vx T_p ahead, e0 the radial offset from the line, L and K (= 0) from the single-track",
        "  parameters, K^ a slow trim: the driver learns the car's understeer, dK^/dt = e0 2 G_c R /",
        "  (T_p^2 vx^4 T_i), which acts like an integral of e0 with time constant T_i and carries over to",
        "  the next, faster test speed (without it the proportional part leaves a path error growing with",
        "  the understeer).",
        f"  Per run: T_a U{ANTICIPATION_S} s, G_a U{GAIN_A}, T_p U{PREVIEW_S} s, G_c U{GAIN_C}, H U{HEADING},"
        f" T_i U{TRIM_S} s,",
        f"  reaction delay U{DELAY_S} s, hand lag U{HAND_LAG_S} s, hand jitter std U{JITTER_DEG} deg (white noise",
        f"  through a {JITTER_BANDWIDTH_HZ:g} Hz 2nd-order Butterworth low-pass; {JITTER_STRAIGHT:g} of it"
        " on the straight).",
        f"- Method 2 driver (open loop): after the straight a raised-cosine steer-in over U{STEER_IN_S} s to the",
        f"  protocol angle **{hold['swa_deg']:.1f} deg** plus a per-run setting error U{SWA_SET_ERR_DEG} deg,"
        " held by hand with",
        f"  three slow corrections (U{HOLD_WOBBLE_DEG} deg each, U{HOLD_WOBBLE_HZ} Hz) and the same hand jitter.  The",
        "  protocol angle is computed, not guessed (`hold_angle`):",
        "  steady-state runs of the noise-free car at 20 km/h, corrected by the measured radius until it",
        "  is 100 m: " + " -> ".join(f"{a:.3f} deg (R = {R:.2f} m)" for a, R in hold["iterations"])
        + f", rounded to {hold['swa_deg']:.1f} deg (R = {hold['radius']:.2f} m).",
        "- Sensors: white noise (std) SWA 0.1 deg, YawRate 0.1 deg/s, Ay 0.05 m/s^2, vx 0.1 km/h (the",
        f"  step-steer generator's), Beta {NOISE['Beta']:g} deg, Roll {NOISE['Roll']:g} deg, Ax {NOISE['Ax']:g} m/s^2;"
        " a constant offset per",
        "  run and channel, normal with std 0.15 deg, 0.1 deg/s, 0.04 m/s^2, 0.1 km/h,"
        f" {OFFSET['Beta']:g} deg, {OFFSET['Roll']:g} deg, {OFFSET['Ax']:g} m/s^2.",
        "",
        "## Files and columns",
        "",
        f"`constant_radius/run01.csv` ... `run{n1:02d}.csv`, `constant_steer/run01.csv` ... `run{n2:02d}.csv`:"
        " one header",
        f"line, comma separated, {1.0 / (DT * DECIMATE):g} Hz (simulated at {1.0 / DT:g} Hz, every {DECIMATE}th sample"
        " written, noise",
        f"added at {1.0 / (DT * DECIMATE):g} Hz), t from 0 s; each run ends with the hold at its last test speed."
        "  The first",
        "five columns are those of data/step_70kph (same units and formats).",
        "",
        "| column | quantity | unit |",
        "|---|---|---|",
        f"| t | time, uniform {DT * DECIMATE:g} s step from 0 | s |",
        "| SWA | steering-wheel (hand-wheel) angle | deg |",
        "| YawRate | yaw rate | deg/s |",
        "| Ay | lateral acceleration, sprung-mass CG, horizontal frame (roll-compensated) | m/s^2 |",
        "| vx | longitudinal speed (body x-velocity) | km/h |",
        "| Beta | side slip angle at the CG, atan(vy/vx) (optical sensor) | deg |",
        "| Roll | roll angle of the sprung mass (SAE: positive right side down) | deg |",
        "| Ax | longitudinal acceleration, CG, body x axis (dvx/dt - r vy) | m/s^2 |",
        "",
        "## Runs",
        "",
        "Straight: end of the straight driving (entry into the circle, or start of the steer-in); first",
        "hold: end of the hold at the initial speed; end: the last sample; test speeds: number of holds,",
        "a_y read over the first and last (noise-free mean of vx r) and the largest increase between",
        "two; max |dv/dt|: over all holds; transitions: peak acceleration (up to 3 m/s^2), settle and hold",
        "times.  The smallest wheel load and the largest |side slip| are noise-free, over the whole run.",
        "",
        "Method 1, constant radius (path: radial offset of the CG from the painted circle, from 3 s",
        "after the entry; rms: from the driver's own line):",
        "",
        "| run | v0 set km/h | straight s | first hold s | end s | test speeds | a_y first / last m/s^2"
        " | max step m/s^2 | max dv/dt m/s^2 | peak acc m/s^2 | settle s | hold s | line m"
        " | path mean (min, max) m | rms m | T_a s | G_a | T_p s | G_c | H | T_i s | delay s | lag s"
        " | jitter deg | end km/h | min wheel load | max slip deg |",
        "|" + "---|" * 27,
    ]
    for r in rows[1]:
        lines.append(
            f"| {r['run']} | {r['v0_set_kmh']:.2f} | {r['straight']:.2f} | {r['t_ramp']:.2f} | {r['t_end']:.2f}"
            f" | {r['n_levels']} | {r['ay_first']:.3f} / {r['ay_last']:.3f} | {r['ay_step_max']:.3f}"
            f" | {r['dvdt_hold_max']:.4f} | {r['trans_acc']:.3f}"
            f" | {r['settle']:.2f} | {r['level_hold']:.2f} | {r['line_offset']:+.3f}"
            f" | {r['e_paint_mean']:+.3f} ({r['e_paint_min']:+.3f}, {r['e_paint_max']:+.3f})"
            f" | {r['e_line_rms']:.3f} | {r['anticipation']:.3f} | {r['gain_a']:.3f} | {r['preview']:.3f}"
            f" | {r['gain_c']:.3f}"
            f" | {r['heading']:.3f} | {r['trim']:.2f} | {r['delay']:.2f} | {r['hand_lag']:.3f} | {r['jitter_deg']:.3f}"
            f" | {r['speed_end_kmh']:.1f} | {r['wheel_load_min']:.3f} | {r['beta_extreme']:+.2f} |"
        )
    lines += [
        "",
        "Method 2, constant steering-wheel angle (SWA: noise-free mean over the second half of the first",
        "hold; radius v/r over it, and v^2/a_y at the end):",
        "",
        "| run | v0 set km/h | straight s | steer-in s | first hold s | end s | test speeds | a_y first / last m/s^2"
        " | max step m/s^2 | max dv/dt m/s^2 | peak acc m/s^2 | settle s | hold s | SWA deg | R start m | R end m"
        " | jitter deg | end km/h | min wheel load | max slip deg |",
        "|" + "---|" * 20,
    ]
    for r in rows[2]:
        lines.append(
            f"| {r['run']} | {r['v0_set_kmh']:.2f} | {r['straight']:.2f} | {r['steer_in']:.2f} | {r['t_ramp']:.2f}"
            f" | {r['t_end']:.2f} | {r['n_levels']} | {r['ay_first']:.3f} / {r['ay_last']:.3f}"
            f" | {r['ay_step_max']:.3f} | {r['dvdt_hold_max']:.4f}"
            f" | {r['trans_acc']:.3f} | {r['settle']:.2f} | {r['level_hold']:.2f} | {r['swa_hold_true']:.2f}"
            f" | {r['radius_start']:.2f} | {r['radius_end']:.1f} | {r['jitter_deg']:.3f} | {r['speed_end_kmh']:.1f}"
            f" | {r['wheel_load_min']:.3f} | {r['beta_extreme']:+.2f} |"
        )
    loc = "/".join(f"{a:g}" for a in AY_LOCAL)
    lines += [
        "",
        "## Characteristic values (independent check for vdspec's metrics)",
        "",
        "Computed by `characteristic_values` in the generator from the **written files** (noise and",
        "offsets included; the noise-free values of the same runs follow in brackets where they differ",
        "in the last digit shown), with these definitions (ISO 4138 / ISO 8855 terms; SAE J670 signs):",
        "",
        "1. Offsets: the means of SWA, YawRate, Ay, Beta, Roll, Ax over the straight driving (t up to",
        "   0.5 s before its end) are subtracted.",
        "2. Steady-state points, found in the file (`steady_segments`): dv/dt is the slope of a",
        "   least-squares line through vx over 2 s; a segment is a stretch from 2 s after the entry /",
        f"   steer-in on with |dv/dt| < {STEADY_ACC:g} m/s^2 lasting at least {STEADY_MIN_S:g} s;"
        f" the mean over its last {POINT_S:g} s is one",
        "   point.  (It finds exactly the test speeds driven in every run, in the files and noise-free;",
        "   the generator checks that.)",
        "3. Per point: path curvature rho = r/v (1/m; r yaw rate in rad/s, v = vx in m/s); understeer",
        f"   angle delta_U = SWA/i_s - L rho (road wheel; i_s = {cst['i_s']:g}, L = {cst['L']:.5f} m),"
        " the steer angle beyond",
        "   the Ackermann angle L/R.",
        "4. Gradients: least-squares straight lines against a_y over the points with"
        f" {AY_LINEAR[0]:g} <= a_y <= {AY_LINEAR[1]:g} m/s^2",
        f"   (linear range: six test speeds), and local ones over a_y +- {LOCAL_BAND:g} m/s^2 at {loc} m/s^2 (three",
        "   test speeds each): steering-wheel angle",
        "   gradient dSWA/da_y (method 1 only: in method 2 the wheel is held), understeer gradient",
        "   U = d delta_U/da_y (road wheel; deg/g = 9.81 x the value; on a constant radius U = (dSWA/da_y)/i_s,",
        "   in method 2 U = -L drho/da_y), side slip gradient dBeta/da_y, roll gradient dRoll/da_y.",
        f"5. Yaw-rate gain r/SWA (1/s) at {V_GAIN_KMH:g} km/h: linear interpolation of r/SWA between the points in",
        "   speed.  Characteristic speed v_char = sqrt(L/U), U in rad/(m/s^2).",
        "",
        "| run | dSWA/da_y deg/(m/s^2) | (dSWA/da_y)/i_s deg/(m/s^2)"
        f" | U deg/(m/s^2) ({AY_LINEAR[0]:g}-{AY_LINEAR[1]:g}) | U at {loc}"
        " | dBeta/da_y deg/(m/s^2) | dRoll/da_y deg/(m/s^2)"
        f" | r/SWA at {V_GAIN_KMH:g} km/h 1/s | v_char km/h |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for m in (1, 2):
        for r in rows[m]:
            cells = _cv_cells(r["cv"], m)
            true = _cv_cells(r["cv_true"], m)
            both = [c if c == tc else f"{c} ({tc})" for c, tc in zip(cells, true, strict=True)]
            lines.append(f"| {METHODS[m]} {r['run']} | " + " | ".join(both) + " |")
        mean = {}
        for key in ("swa_grad", "U_swa", "U", "beta_grad", "roll_grad", "yaw_gain"):
            mean[key] = float(np.mean([r["cv"][key] for r in rows[m]]))
        mean["U_local"] = {a: float(np.mean([r["cv"]["U_local"][a] for r in rows[m]])) for a in AY_LOCAL}
        u_rad = math.radians(mean["U"])
        mean["v_char_kmh"] = math.sqrt(cst["L"] / u_rad) * 3.6 if u_rad > 0 else math.inf
        lines.append(f"| **{METHODS[m]} mean** | " + " | ".join(_cv_cells(mean, m)) + " |")
    stc = [_f(st["swa_grad"], "%.3f"), _f(st["U"], "%.4f"), _f(st["U"], "%.4f"), "(linear)",
           _f(st["beta_grad"], "%.3f"), "--", _f(st["yaw_gain"], "%.4f"), _f(st["v_char_kmh"], "%.0f")]
    lines += [
        "| single-track model (`single_track_parameters`) | " + " | ".join(stc) + " |",
        "",
        _para(
            "(dSWA/da_y)/i_s is the understeer gradient of method 1 with the nominal (painted) radius; U uses the"
            " measured curvature r/v.  On the circle the driver weaves slowly about the line (the momentary radius v/r"
            " of a 2 s point varies by about +-1 %, the path by only a decimetre), which moves the SWA of each point by"
            " up to about +-0.25 deg but not its understeer angle; the measured curvature instead carries the speed"
            " sensor's offset (it cannot be zeroed on the straight: a 0.1 km/h offset is 0.5 % of L/R at 20 km/h and"
            " 0.2 % at 60 km/h, which tilts the fit over the linear range by about -0.0013 deg/(m/s^2) per +0.1 km/h)."
            f"  Method 1: (dSWA/da_y)/i_s {_rng(rows[1], 'cv', 'U_swa')}"
            f" (noise-free {_rng(rows[1], 'cv_true', 'U_swa')}), U {_rng(rows[1], 'cv', 'U')}"
            f" (noise-free {_rng(rows[1], 'cv_true', 'U')}); method 2: U {_rng(rows[2], 'cv', 'U')}"
            f" (noise-free {_rng(rows[2], 'cv_true', 'U')}).  A metric should use the measured"
            " curvature and correct, or at least state, the speed offset."),
        "",
        _para(
            "Single-track values: delta = L/R + U a_y with U = K L, K = m/L^2 (lr/cf - lf/cr)"
            f" = {st['K']:.3g} s^2/m^2; dSWA/da_y = i_s U on a constant radius; beta = lr/R - m lf a_y/(L cr), so"
            " dBeta/da_y = -m lf/(L cr); r/SWA = v/(i_s L (1 + K v^2)); v_char = sqrt(1/K).  Both axles have the same"
            " cornering stiffness per unit load, so the derived single-track model is exactly neutral steer (K = 0,"
            " v_char infinite; docs/example.md); the multibody car understeers a little (U"
            f" {_rng(rows[1] + rows[2], 'cv_true', 'U')} deg/(m/s^2) noise-free at the road wheel in the linear range,"
            " growing with a_y), has a smaller side slip gradient on the circle, and"
            f" {100 * (1 - np.mean([r['cv_true']['yaw_gain'] for r in rows[1] + rows[2]]) / st['yaw_gain']):.1f} % less"
            f" yaw-rate gain at {V_GAIN_KMH:g} km/h.  The side slip gradient of method 2 is larger in magnitude because"
            " its path curvature falls as a_y rises (beta = lr rho - m lf a_y/(L cr))."),
    ]
    return "\n".join(lines) + "\n"


# --- generate ------------------------------------------------------------------------------------


def generate(out_dir: Path, n_runs: int = N_RUNS, seed: int = SEED, runs: list[int] | None = None,
             methods: tuple[int, ...] = (1, 2), write_readme: bool = True, protocol: dict | None = None,
             verbose: bool = False) -> dict:
    """Write constant_radius/run01.csv ..., constant_steer/run01.csv ... (and README.md) into out_dir.

    ``runs`` selects run numbers (default 1..n_runs) and ``methods`` the methods; a run's content
    depends only on seed, method, run number and the protocol.  ``protocol`` (default: computed,
    probe and hold angle) can be passed to skip that step (tests)."""
    out_dir = Path(out_dir)
    config = tv.TestVehicleConfig()
    vehicle = RampCruiseVehicle(config)
    if protocol is None:
        t0 = time.perf_counter()
        probe = probe_limit(vehicle, verbose=verbose)
        hold = hold_angle(vehicle)
        protocol = {"probe": probe, "hold": hold, "ay_end": ay_end(probe["ay_limit"]), "swa_hold_deg": hold["swa_deg"],
                    "ramp_bias": ramp_bias(vehicle, hold["swa_deg"])}
        if verbose:
            print(f"protocol: last test speed a_y = {protocol['ay_end']:.1f} m/s^2,"
                  f" method 2 angle {hold['swa_deg']:.1f} deg"
                  f" (R = {hold['radius']:.2f} m at {V0_KMH:g} km/h)  [{time.perf_counter() - t0:.1f} s]", flush=True)
    rows = {1: [], 2: []}
    for m in methods:
        d = out_dir / METHODS[m]
        d.mkdir(parents=True, exist_ok=True)
        for i in runs if runs is not None else range(1, n_runs + 1):
            t_run = time.perf_counter()
            cond, rng = draw_run(seed, m, i)
            res = simulate_run(vehicle, m, cond, rng, protocol)
            name = f"run{i:02d}"
            write_csv(d / f"{name}.csv", res["t"], res["meas"])
            row = summarize(name, m, res, cond, protocol)
            row["seconds"] = time.perf_counter() - t_run
            rows[m].append(row)
            if verbose:
                cv = row["cv"]
                print(f"{METHODS[m]} {name}: {row['t_end']:.1f} s, end {row['speed_end_kmh']:.1f} km/h"
                      f" a_y {row['ay_end_true']:.2f},"
                      f" min wheel load {row['wheel_load_min']:.3f}; dSWA/day {cv['swa_grad']:.3f} deg/(m/s^2),"
                      f" U {cv['U']:.4f} deg/(m/s^2), dBeta/day {cv['beta_grad']:.3f}, dRoll/day {cv['roll_grad']:.3f},"
                      f" r/SWA@{V_GAIN_KMH:g} {cv['yaw_gain']:.4f} 1/s, v_char {cv['v_char_kmh']:.0f} km/h"
                      f"  [{row['seconds']:.1f} s]",
                      flush=True)
    if write_readme:
        (out_dir / "README.md").write_text(readme(seed, rows, protocol, config, vehicle.p), encoding="utf-8",
                                           newline="\n")
    return {"rows": rows, "protocol": protocol}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "data" / "steady_state_circular")
    ap.add_argument("--runs", type=int, default=N_RUNS, help="runs per method")
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--probe", action="store_true", help="only run the limit probe and print it")
    a = ap.parse_args(argv)
    t_start = time.perf_counter()
    if a.probe:
        probe_limit(verbose=True)
        return 0
    out = generate(a.out, a.runs, a.seed, verbose=True)
    n = sum(len(v) for v in out["rows"].values())
    size = sum(f.stat().st_size for f in Path(a.out).rglob("*") if f.is_file())
    print(f"wrote {n} runs and README.md to {a.out} ({size / 1e6:.2f} MB) in {time.perf_counter() - t_start:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
