"""Generate the bundled example's sine-with-dwell "measurements" (synthetic, reproducible).

    .venv/bin/python examples/generate_sine_with_dwell.py      # writes data/sine_with_dwell_80kph/

The manoeuvre is the FMVSS 126 electronic-stability-control test (49 CFR 571.126; ISO 19365 for
validating a simulation of it), run on the passive test vehicle (it has no ESC):

1. Slowly increasing steer (S7.6): 80 km/h held by the cruise control, the hand wheel ramped at
   13.5 deg/s to about 0.5 g, three runs counter-clockwise and three clockwise.  From each run
   the angle at 0.3 g is found by linear regression; the mean of the six magnitudes, rounded to
   0.1 deg, is the angle A (S7.6.1).
2. Sine with dwell (S7.9): coasting from 80 km/h, a 0.7 Hz sine of the hand wheel with a 500 ms
   dwell at its second peak, amplitudes 1.5A, 2.0A, ... in 0.5A steps up to the greater of 6.5A
   and 270 deg (300 deg cap), three repeats per amplitude, clockwise first (to the RIGHT; SAE J670
   axes as in the other examples, so SWA, YawRate and Ay start positive).
3. The regulation's post-processing (S7.11), implemented here independently of vdspec: 12-pole
   phaseless Butterworth filters, the zeroing range from the 75 deg/s steering rate, beginning
   and completion of steer (BOS, COS), the first yaw-rate peak after the steer reversal, the
   yaw-rate ratios at COS + 1.00 s and COS + 1.75 s (S5.2.1/S5.2.2: at most 35 % and 20 %) and the
   lateral displacement at BOS + 1.07 s by double integration of Ay (S5.2.3: at least 1.83 m,
   judged at 5A and above).  The memo with the definitions is summarised in the README.

The "real car" is the step-steer example's test vehicle (examples/test_vehicle.py: commonroad
multibody model, steering ratio, servo, cruise control).  This file adds

* coasting (``CoastingTestVehicle``): at the start of steer the cruise control lets go, the
  acceleration input of the multibody model is zero from then on (no drive or brake torque; the
  model has no aerodynamic drag, rolling resistance or engine braking, so only the tyre forces
  slow the car);
* the steering robot (``SteeringRobot``): the regulation's profile with per-run amplitude,
  frequency and dwell-time errors of a good robot, through a rate-limited position servo with
  velocity feed-forward (no lag on the sine, the corners at the start and end slightly rounded);
* the validity check: the multibody model has no wheel lift-off -- a tyre whose load would go
  negative stays "glued" to the road and pulls -- so a run is used only if every tyre load stays
  positive over the whole file.  The amplitude series stops at the first amplitude with a run
  outside that domain (the regulation itself has no such stop; see the README).  A noise-free
  scan of the whole regulation series documents what the model does beyond the stop;
* the sensors of the step-steer generator (noise and per-run offsets) plus a lateral velocity
  channel, and the CSV writer.

Deterministic: run r draws from numpy.random.default_rng([seed, r]) (seed 126 by default):
r = 1..6 for the slowly increasing steer (1-3 counter-clockwise, 4-6 clockwise) and
r = 100*k + j for repeat j of the k-th amplitude of the series, so a run does not depend on how
many runs are generated, and running the generator twice gives byte-identical files.  Requires
the optional dependency group ``generate``.
"""

from __future__ import annotations

import argparse
import collections
import importlib.util
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.signal import butter, sosfiltfilt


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
DEFAULT_CONFIG = tv.TestVehicleConfig()  # frozen: one shared default
step = _load_example("_vdspec_example_generate_step_steer", "generate_step_steer.py")

ROOT = Path(__file__).resolve().parents[1]
SEED = 126  # FMVSS 126, like 7401 (ISO 7401) for the step and 3888 for the lane change
DT = step.DT  # 0.01 s, 100 Hz
FINE_DT = 0.001  # s, the robot's servo loop
G = tv.G  # 9.81 m/s^2
COLUMNS = step.COLUMNS + ("vy",)  # t, SWA, YawRate, Ay, vx as in data/step_70kph, plus vy
FORMATS = step.FORMATS + ("%.4f",)
NOISE = {**step.NOISE, "vy": 0.02}  # sensor white-noise std (vy: m/s, an inertial/GNSS platform)
OFFSET = {**step.OFFSET, "vy": 0.02}  # per-run sensor offset std

# --- the protocol (49 CFR 571.126) ---------------------------------------------------------------
SPEED_KMH = 80.0  # S7.6, S7.9.2: 80 +- 2 km/h
SIS_RATE_DPS = 13.5  # S7.6: hand-wheel ramp, deg/s
SIS_END_DEG = 30.0  # the robot's programmed end of the ramp: about 0.55 g on this car ("approximately 0.5g")
SIS_HOLD_S = 0.4  # s recorded after the end of the ramp
SIS_DURATION = 4.6  # s per SIS file
SIS_RUNS = (("ccw", -1, (1, 2, 3)), ("cw", +1, (4, 5, 6)))  # S7.6: two series of three
A_LEVEL_G = 0.3  # S7.6.1: A is the angle at 0.3 g ...
A_FIT_G = (0.2, 0.4)  # ... by linear regression; the fitting range is not in the regulation (this file's choice)
A_FIT_ALTERNATIVES_G = ((0.1, 0.5), (0.15, 0.45), (0.25, 0.35))  # reported for sensitivity only
SWD_FREQ_HZ = 0.7  # S7.9.1
SWD_DWELL_S = 0.5  # S7.9.1: 500 ms at the second peak
SCALAR_START, SCALAR_STEP = 1.5, 0.5  # S7.9.3/S7.9.4
SCALAR_LAST = 6.5  # the final run: max(6.5A, 270 deg), 300 deg if 6.5A > 300 deg
FINAL_MIN_DEG, FINAL_CAP_DEG = 270.0, 300.0
REPEATS = 3  # per amplitude (ISO 19364/19365: at least three physical runs)
DIRECTION = +1  # clockwise first (to the right), the other examples' turn direction
SWD_DURATION = 7.5  # s per file: >= 1.3 s straight, the 1.93 s steer, >= 3.9 s after COS
# S5.2 limits
RATIO_100_MAX, RATIO_175_MAX = 0.35, 0.20
DISPLACEMENT_MIN_M = 1.83  # GVWR <= 3500 kg
DISPLACEMENT_FROM_SCALAR = 5.0  # S5.2: responsiveness judged at 5A and above
# S7.11 processing
FC_SWA_HZ, FC_RESPONSE_HZ = 10.0, 6.0  # 12-pole phaseless Butterworth cut-offs
ZERO_RATE_DPS, ZERO_HOLD_S, ZERO_RANGE_S = 75.0, 0.2, 1.0  # zeroing range
BOS_DEG = 5.0
T_RATIO = (1.0, 1.75)  # s after COS
T_DISPLACEMENT = 1.07  # s after BOS

# --- what varies run to run (uniform ranges) -----------------------------------------------------
SPEED_SET_KMH = (79.0, 81.0)  # cruise-control set speed before the steer (regulation: 80 +- 2)
SIS_LEAD_IN_S = (1.2, 1.6)  # straight driving before the ramp
SWD_LEAD_IN_S = (1.3, 1.6)  # straight driving before the steer (>= 1 s zeroing range + margin)
ROBOT_AMP_ERR = (-0.005, 0.005)  # relative amplitude (SIS: ramp-rate) error of the robot
ROBOT_FREQ_ERR = (-0.002, 0.002)  # relative error of the robot's time base (0.7 Hz)
ROBOT_DWELL_ERR_S = (-0.005, 0.005)  # dwell-time error
# the robot's position servo (not varied): velocity feed-forward, 12 Hz, damping 0.9, 1200 deg/s (S6.3.4)
ROBOT_WN = 2.0 * math.pi * 12.0
ROBOT_ZETA = 0.9
ROBOT_RATE_LIMIT_DPS = 1200.0
MAX_RHS_CALLS = 150_000  # a run needs about 12 000; past this the model has lost the car (spin, roll-over)


# --- the test vehicle, coasting -------------------------------------------------------------------


class CoastingTestVehicle(tv.TestVehicle):
    """The test vehicle whose cruise control lets go at ``release`` (s): the regulation's coast.

    From ``release`` on, the multibody model's acceleration input is zero (no drive or brake
    torque) and the cruise control's integrator is frozen; before it, the cruise control holds
    the set speed as usual.  ``release=None`` keeps the cruise control on (slowly increasing steer).

    Every right-hand-side evaluation is recorded (time and state) in ``history``; ``simulate``
    evaluates the right-hand side once more at each output sample after the integration, so the
    last len(t) entries are exactly the states at the output samples (used for the tyre loads,
    roll angle and the ground-frame position, which ``simulate`` does not return).
    """

    def __init__(self, config: tv.TestVehicleConfig = DEFAULT_CONFIG, release: float | None = None,
                 max_calls: int = MAX_RHS_CALLS):
        super().__init__(config)
        self.release = release
        self.max_calls = max_calls
        self.calls = 0
        self._coast = False
        self.history: collections.deque = collections.deque(maxlen=1)
        mb = self._f
        self._f = lambda x, u, p: mb(x, [u[0], 0.0] if self._coast else u, p)

    def _rhs(self, t, z, swa, v_set):
        self._coast = self.release is not None and t >= self.release
        self.history.append((t, z))
        self.calls += 1
        if self.calls > self.max_calls:  # a deterministic budget instead of a wall-clock timeout
            raise RuntimeError(f"integration stalled: more than {self.max_calls} right-hand-side evaluations")
        f, u_steer, u_acc = super()._rhs(t, z, swa, v_set)
        if self._coast:
            f[-1] = 0.0  # cruise-control integrator frozen
            u_acc = 0.0
        return f, u_steer, u_acc

    def run(self, t: np.ndarray, swa, v_set: float) -> dict:
        """``simulate`` plus the output-sample states: tyre loads (N, [4, n]), roll (rad), X, Y (m).

        On a failed integration (the multibody model raises, e.g. a division by zero once a wheel
        is lifted and the car spins), returns ``{"failed": message, "t_fail": time}``.
        """
        self.history = collections.deque(maxlen=len(t))
        self.calls = 0
        try:
            out = self.simulate(t, swa, v_set)
        except (ArithmeticError, RuntimeError, ValueError) as e:
            t_fail, z = self.history[-1] if self.history else (float("nan"), np.full(tv.N_MB + 2, np.nan))
            state = {"roll_deg": math.degrees(z[tv.IX_ROLL]), "heading_deg": math.degrees(z[tv.IX_YAW]),
                     "vx_kmh": 3.6 * z[tv.IX_VX]}
            return {"failed": f"{type(e).__name__}: {e}", "t_fail": float(t_fail), "state": state}
        Z = np.array([z for _, z in self.history]).T
        out["tyre_loads"] = tyre_loads(Z, self.p)
        out["roll"] = Z[tv.IX_ROLL].copy()
        out["X"] = Z[tv.IX_X].copy()
        out["Y"] = Z[tv.IX_Y].copy()
        out["yaw"] = Z[tv.IX_YAW].copy()
        out["vy"] = Z[tv.IX_VY].copy()
        return out


def tyre_loads(Z: np.ndarray, p) -> np.ndarray:
    """Vertical tyre forces (N) LF, RF, LR, RR from the states, exactly as vehicle_dynamics_mb has
    them (tyre deflection times K_zt; unsprung heave x17/x22 and roll x14/x19, 0-based 16/21, 13/18)."""
    zf, rf, zr, rr = Z[16], Z[13], Z[21], Z[18]
    return np.array(
        [
            (zf + p.R_w * (np.cos(rf) - 1.0) - 0.5 * p.T_f * np.sin(rf)) * p.K_zt,
            (zf + p.R_w * (np.cos(rf) - 1.0) + 0.5 * p.T_f * np.sin(rf)) * p.K_zt,
            (zr + p.R_w * (np.cos(rr) - 1.0) - 0.5 * p.T_r * np.sin(rr)) * p.K_zt,
            (zr + p.R_w * (np.cos(rr) - 1.0) + 0.5 * p.T_r * np.sin(rr)) * p.K_zt,
        ]
    )


# --- the steering robot ---------------------------------------------------------------------------


def swd_profile(tau: np.ndarray, amplitude: float, freq: float = SWD_FREQ_HZ, dwell: float = SWD_DWELL_S) -> np.ndarray:
    """The regulation's sine with dwell (S7.9.1), first half cycle positive, tau from the start."""
    tau = np.asarray(tau, dtype=float)
    T = 1.0 / freq
    w = 2.0 * math.pi * freq
    out = np.zeros_like(tau)
    a = (tau > 0.0) & (tau < 0.75 * T)
    b = (tau >= 0.75 * T) & (tau < 0.75 * T + dwell)
    c = (tau >= 0.75 * T + dwell) & (tau < T + dwell)
    out[a] = amplitude * np.sin(w * tau[a])
    out[b] = -amplitude
    out[c] = amplitude * np.sin(w * (tau[c] - dwell))
    return out


def robot_servo(command: np.ndarray, dt: float = FINE_DT) -> np.ndarray:
    """The robot's hand-wheel position (deg) following its program (deg).

    A position servo with velocity feed-forward, x'' = wn^2 (u - x) + 2 zeta wn (u' - x')
    (natural frequency ROBOT_WN, damping ROBOT_ZETA), so it tracks the sine without lag and rounds
    the program's corners (start and end of the steer) with a small overshoot; the hand-wheel rate
    is limited to ROBOT_RATE_LIMIT_DPS.  Semi-implicit Euler on the 1 ms grid."""
    ud = np.gradient(command, dt)
    pos = np.empty_like(command)
    x, v = float(command[0]), 0.0
    wn2, c = ROBOT_WN**2, 2.0 * ROBOT_ZETA * ROBOT_WN
    lim = ROBOT_RATE_LIMIT_DPS
    for k, (u, du) in enumerate(zip(command.tolist(), ud.tolist(), strict=True)):
        pos[k] = x
        v += dt * (wn2 * (u - x) + c * (du - v))
        v = min(max(v, -lim), lim)
        x += dt * v
    return pos


@dataclass(frozen=True)
class SteeringRobot:
    """The hand-wheel angle of one run: program on a 1 ms grid, through the servo."""

    t0: float  # start of the fine grid (s)
    program: np.ndarray  # deg, what the robot is told
    swa: np.ndarray  # deg, where the hand wheel is

    def signal(self) -> tv.SampledSignal:
        return tv.SampledSignal(self.t0, FINE_DT, np.radians(self.swa))


def make_robot(program_of_tau, t_start: float, t_from: float, t_to: float) -> SteeringRobot:
    n = int(round((t_to - t_from) / FINE_DT)) + 1
    tg = t_from + np.arange(n) * FINE_DT
    prog = program_of_tau(tg - t_start)
    return SteeringRobot(float(tg[0]), prog, robot_servo(prog))


# --- runs -----------------------------------------------------------------------------------------


def draw_sis(seed: int, run: int, direction: int) -> tuple[dict, np.random.Generator]:
    rng = np.random.default_rng([seed, run])
    u = rng.uniform
    cond = {
        "kind": "sis",
        "direction": direction,
        "speed_kmh": u(*SPEED_SET_KMH),
        "t_start": u(*SIS_LEAD_IN_S),
        "rate_err": u(*ROBOT_AMP_ERR),
        "offset": {k: rng.normal(0.0, s) for k, s in OFFSET.items()},
    }
    return cond, rng


def draw_swd(seed: int, run: int, amplitude_deg: float, direction: int = DIRECTION) -> tuple[dict, np.random.Generator]:
    rng = np.random.default_rng([seed, run])
    u = rng.uniform
    cond = {
        "kind": "swd",
        "direction": direction,
        "amplitude_deg": amplitude_deg,
        "speed_kmh": u(*SPEED_SET_KMH),
        "t_start": u(*SWD_LEAD_IN_S),
        "amp_err": u(*ROBOT_AMP_ERR),
        "freq_err": u(*ROBOT_FREQ_ERR),
        "dwell_err": u(*ROBOT_DWELL_ERR_S),
        "offset": {k: rng.normal(0.0, s) for k, s in OFFSET.items()},
    }
    return cond, rng


def nominal_swd(amplitude_deg: float, direction: int = DIRECTION) -> dict:
    """A noise-free run at exactly 80 km/h with a perfect program (for the scan)."""
    return {
        "kind": "swd", "direction": direction, "amplitude_deg": amplitude_deg, "speed_kmh": SPEED_KMH,
        "t_start": 1.5, "amp_err": 0.0, "freq_err": 0.0, "dwell_err": 0.0,
        "offset": {k: 0.0 for k in OFFSET},
    }


def robot_for(cond: dict, t_from: float, t_to: float) -> SteeringRobot:
    s = cond["direction"]
    if cond["kind"] == "sis":
        rate = SIS_RATE_DPS * (1.0 + cond["rate_err"])
        end = SIS_END_DEG * (1.0 + cond["rate_err"])
        prog = lambda tau: s * np.clip(rate * tau, 0.0, end)  # noqa: E731
    else:
        amp = cond["amplitude_deg"] * (1.0 + cond["amp_err"])
        f = SWD_FREQ_HZ * (1.0 + cond["freq_err"])
        dwell = SWD_DWELL_S + cond["dwell_err"]
        prog = lambda tau: s * swd_profile(tau, amp, f, dwell)  # noqa: E731
    return make_robot(prog, cond["t_start"], t_from, t_to)


def simulate_run(cond: dict, rng: np.random.Generator | None, duration: float, config=DEFAULT_CONFIG) -> dict:
    """One run; ``rng`` None gives noise-free 'measurements'.  Returns signals, states, validity."""
    n = int(round(duration / DT)) + 1
    t = np.arange(n) * DT
    robot = robot_for(cond, -config.settle_time, duration + DT)
    release = cond["t_start"] if cond["kind"] == "swd" else None
    vehicle = CoastingTestVehicle(config, release=release)
    out = vehicle.run(t, robot.signal(), cond["speed_kmh"] / 3.6)
    res = {"t": t, "cond": cond, "robot": robot, "out": out}
    if "failed" in out:
        res["valid"] = False
        res["why"] = f"integration failed at t = {out['t_fail']:.2f} s ({out['failed']})"
        return res
    true = {
        "SWA": np.degrees(out["steering_wheel_angle"]),
        "YawRate": np.degrees(out["yaw_rate"]),
        "Ay": out["lateral_acceleration"],
        "vx": out["speed"] * 3.6,
        "vy": out["vy"],
    }
    if rng is None:
        meas = {k: v.copy() for k, v in true.items()}
    else:
        meas = {k: true[k] + cond["offset"][k] + rng.normal(0.0, NOISE[k], n) for k in true}
    fz = out["tyre_loads"]
    res.update(true=true, meas=meas, min_load=float(fz.min()),
               min_load_wheel=("LF", "RF", "LR", "RR")[int(np.argmin(fz.min(axis=1)))])
    lifted = fz.min(axis=0) < 0.0
    res["valid"] = not lifted.any()
    res["why"] = "" if res["valid"] else (
        f"tyre load below zero ({res['min_load_wheel']}, min {res['min_load']:.0f} N)"
        f" from t = {t[np.argmax(lifted)]:.2f} s,"
        f" {int(lifted.sum())} samples"
    )
    return res


def write_csv(path: Path, t: np.ndarray, meas: dict) -> None:
    cols = [t] + [meas[k] for k in COLUMNS[1:]]
    lines = [",".join(COLUMNS)]
    for row in zip(*cols, strict=True):
        lines.append(",".join(step._fmt(f, v) for f, v in zip(FORMATS, row, strict=True)))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8", newline="\n")


# --- the regulation's processing (S7.6.1, S7.11, S5.2) ---------------------------------------------


def phaseless_butterworth(x: np.ndarray, fc: float, fs: float = 1.0 / DT) -> np.ndarray:
    """'12-pole phaseless Butterworth': a 6th-order Butterworth low-pass (-3 dB at fc per pass) run
    forwards and backwards (scipy sosfiltfilt, odd padding)."""
    sos = butter(6, fc, btype="low", fs=fs, output="sos")
    return sosfiltfilt(sos, np.asarray(x, dtype=float))


def _crossing(t: np.ndarray, y: np.ndarray, level: float, k: int) -> float:
    """Time where y crosses level between samples k-1 and k (linear interpolation)."""
    return float(t[k - 1] + (level - y[k - 1]) / (y[k] - y[k - 1]) * (t[k] - t[k - 1]))


def round_half_up(x: float, nd: int = 1) -> float:
    q = 10.0**nd
    return math.floor(abs(x) * q + 0.5) / q * (1.0 if x >= 0 else -1.0)


def sis_angle(t: np.ndarray, meas: dict, t_start: float, fit_g: tuple[float, float] = A_FIT_G) -> dict:
    """S7.6.1: the hand-wheel angle (deg, signed) at |ay| = 0.3 g from one slowly increasing steer run.

    SWA filtered at 10 Hz, Ay at 6 Hz (S7.11.1, S7.11.3), both zeroed with the static data before
    the ramp (the mean over t < t_start - 0.2 s); ay = b0 + b1 * SWA fitted by least squares over
    the samples with fit_g[0] g <= |ay| <= fit_g[1] g, then A = (+-0.3 g - b0) / b1.  Ay needs no
    roll or position correction (the test vehicle's Ay is at the CG, in the horizontal frame)."""
    swa = phaseless_butterworth(meas["SWA"], FC_SWA_HZ)
    ay = phaseless_butterworth(meas["Ay"], FC_RESPONSE_HZ)
    static = t < t_start - 0.2
    swa = swa - swa[static].mean()
    ay = ay - ay[static].mean()
    # the ramp (and only the ramp's first passage through the range)
    sign = 1.0 if np.median(swa[-20:]) > 0 else -1.0
    g = sign * ay / G
    first_out = np.flatnonzero((g > fit_g[1]) & (t > t_start))
    k_end = int(first_out[0]) if len(first_out) else len(t)
    sel = (g >= fit_g[0]) & (g <= fit_g[1]) & (t > t_start) & (np.arange(len(t)) < k_end)
    b1, b0 = np.polyfit(swa[sel], ay[sel], 1)
    A = (sign * A_LEVEL_G * G - b0) / b1
    return {"A": float(A), "n_fit": int(sel.sum()), "gain": float(b1), "ay_max_g": float(np.abs(ay).max() / G)}


def swd_metrics(t: np.ndarray, meas: dict, direction: int = DIRECTION, hold_check: bool = True) -> dict:
    """S7.11 and S5.2 on one sine-with-dwell run (measured or noise-free signals).

    Returns the end of the zeroing range, BOS, COS, the second-peak yaw rate (deg/s, signed), the
    yaw rates at COS + 1.00 / 1.75 s, the ratios (signed; <= 0.35 / 0.20 passes) and the lateral
    displacement at BOS + 1.07 s (m, positive in the initial steer direction), plus the speed at BOS.

    ``hold_check`` False drops the 200 ms validity check of S7.11.5.1 (the zeroing range then ends at
    the first instant |rate| > 75 deg/s): not the regulation, reported where the check skips the
    start of the steer (small amplitudes, whose opening rate stays above 75 deg/s for < 200 ms)."""
    s = float(direction)
    swa = phaseless_butterworth(meas["SWA"], FC_SWA_HZ)  # S7.11.1
    yr = phaseless_butterworth(meas["YawRate"], FC_RESPONSE_HZ)  # S7.11.2
    ay = phaseless_butterworth(meas["Ay"], FC_RESPONSE_HZ)  # S7.11.3 (no roll/position correction needed)
    # S7.11.4: steering rate, 0.1 s running average (centred, 11 samples)
    rate = np.gradient(swa, t)
    w = int(round(0.1 / DT)) + 1
    rate = np.convolve(rate, np.ones(w) / w, mode="same")
    # S7.11.5: first instant |rate| > 75 deg/s that stays above for >= 200 ms
    above = np.abs(rate) > ZERO_RATE_DPS
    hold = int(round(ZERO_HOLD_S / DT))
    k75 = None
    starts = np.flatnonzero(above[1:] & ~above[:-1]) + 1
    for k in starts:
        if not hold_check or (k + hold < len(t) and above[k : k + hold + 1].all()):
            k75 = int(k)
            break
    if k75 is None:
        raise ValueError("no zeroing range: the steering rate never stays above 75 deg/s for 200 ms")
    skipped = int(np.sum(starts < k75))  # earlier exceedances rejected by the 200 ms check
    t75 = float(t[k75])
    zr = (t >= t75 - ZERO_RANGE_S) & (t < t75)
    if t75 - ZERO_RANGE_S < t[0] - 1e-9:
        raise ValueError(f"zeroing range starts before the record ({t75 - ZERO_RANGE_S:.2f} s)")
    swa, yr, ay = swa - swa[zr].mean(), yr - yr[zr].mean(), ay - ay[zr].mean()
    # S7.11.6: BOS, first time s*SWA reaches 5 deg after the end of the zeroing range
    k = k75 + int(np.argmax(s * swa[k75:] >= BOS_DEG))
    bos = _crossing(t, s * swa, BOS_DEG, k)
    # the SWA's sign change between the first and second peak, then the second (dwell) peak
    k_rev = k + int(np.argmax(s * swa[k:] < 0.0))
    t_rev = _crossing(t, s * swa, 0.0, k_rev)
    k_dwell = k_rev + int(np.argmax(s * swa[k_rev:] <= -0.5 * np.abs(swa).max()))
    # S7.11.7: COS, SWA back to zero after the dwell (first crossing from the second-peak side)
    k_cos = k_dwell + int(np.argmax(s * swa[k_dwell:] >= 0.0))
    cos = _crossing(t, s * swa, 0.0, k_cos)
    # S7.11.8: the first local yaw-rate peak produced by the reversal: after the SWA sign change,
    # the first local extremum of the yaw rate with the sign opposite to the initial steer
    r = -s * yr  # positive in the reversal's direction
    peak_k = None
    for j in range(k_rev + 1, len(t) - 1):
        if r[j] > 0.0 and r[j] >= r[j - 1] and r[j] >= r[j + 1]:
            peak_k = j
            break
    if peak_k is None:
        raise ValueError("no yaw-rate peak after the steering reversal")
    peak = float(yr[peak_k])
    y100 = float(np.interp(cos + T_RATIO[0], t, yr))
    y175 = float(np.interp(cos + T_RATIO[1], t, yr))
    # S7.11.9: lateral velocity and displacement, both zeroed at BOS, at BOS + 1.07 s
    m = t > bos
    tt = np.concatenate(([bos], t[m]))
    aa = np.concatenate(([np.interp(bos, t, ay)], ay[m]))
    v = np.concatenate(([0.0], np.cumsum(0.5 * (aa[1:] + aa[:-1]) * np.diff(tt))))
    y = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(tt))))
    disp = s * float(np.interp(bos + T_DISPLACEMENT, tt, y))
    return {
        "t75": t75,
        "t75_first": float(t[starts[0]]),
        "skipped": skipped,
        "zero_swa_span": float(np.ptp(swa[zr])),  # SWA range inside the zeroing range (0 if static)
        "bos": bos,
        "t_reversal": t_rev,
        "cos": cos,
        "t_peak": float(t[peak_k]),
        "peak": peak,
        "yaw_100": y100,
        "yaw_175": y175,
        "ratio_100": y100 / peak,
        "ratio_175": y175 / peak,
        "displacement": disp,
        "speed_bos_kmh": float(np.interp(bos, t, meas["vx"])),
    }


def true_displacement(t: np.ndarray, out: dict, bos: float, direction: int = DIRECTION) -> float:
    """Ground truth of S5.2.3: the CG's distance from its initial straight path (heading 0 at the
    start, SAE y to the right), Y(BOS + 1.07 s) - Y(BOS), positive in the initial steer direction."""
    Y = out["Y"]
    return direction * float(np.interp(bos + T_DISPLACEMENT, t, Y) - np.interp(bos, t, Y))


def amplitude_series(A: float) -> list[tuple[str, float, float]]:
    """(label, scalar, commanded amplitude deg) of S7.9.3/S7.9.4: 1.5A, 2.0A, ... in 0.5A steps,
    none above the final run; the final run is max(6.5A, 270 deg), or 300 deg if 6.5A > 300 deg."""
    final = FINAL_CAP_DEG if SCALAR_LAST * A > FINAL_CAP_DEG else max(SCALAR_LAST * A, FINAL_MIN_DEG)
    out = []
    k = 0
    while True:
        sc = SCALAR_START + SCALAR_STEP * k
        if sc * A >= final - 1e-9:
            break
        out.append((f"a{sc:.1f}", sc, sc * A))
        k += 1
    sc = final / A
    label = f"a{sc:.1f}" if abs(sc * 2 - round(sc * 2)) < 1e-9 else f"{final:.0f}deg"
    out.append((label, sc, final))
    return out


# --- the generator ---------------------------------------------------------------------------------


def run_sis(seed: int, verbose: bool = False) -> list[dict]:
    rows = []
    for name, direction, runs in SIS_RUNS:
        for j, r in enumerate(runs, start=1):
            t_run = time.perf_counter()
            cond, rng = draw_sis(seed, r, direction)
            res = simulate_run(cond, rng, SIS_DURATION)
            if not res["valid"]:
                raise RuntimeError(f"slowly increasing steer run {r}: {res['why']}")
            fit = sis_angle(res["t"], res["meas"], cond["t_start"])
            alts = {fg: sis_angle(res["t"], res["meas"], cond["t_start"], fg)["A"] for fg in A_FIT_ALTERNATIVES_G}
            row = {
                "file": f"sis_{name}_run{j:02d}.csv", "rng_run": r, "direction": name, "res": res,
                "speed_kmh": float(res["meas"]["vx"][res["t"] < cond["t_start"] + 2.0].mean()),
                "A_raw": fit["A"], "A": round_half_up(fit["A"], 1), "n_fit": fit["n_fit"], "alts": alts,
                "ay_max_g": fit["ay_max_g"], "min_load": res["min_load"],
                "A_true": sis_angle(res["t"], res["true"], cond["t_start"])["A"],
            }
            rows.append(row)
            if verbose:
                print(
                    f"SIS {row['file']}: speed {row['speed_kmh']:.2f} km/h,"
                    f" ramp {SIS_RATE_DPS * (1 + cond['rate_err']):.3f}"
                    f" deg/s from {cond['t_start']:.2f} s, A {fit['A']:+.3f} deg -> {row['A']:+.1f}"
                    f" (noise-free {row['A_true']:+.3f}; {fit['n_fit']} samples), max |ay| {fit['ay_max_g']:.3f} g,"
                    f" min tyre load {res['min_load']:.0f} N  [{time.perf_counter() - t_run:.1f} s]",
                    flush=True,
                )
    return rows


def swd_row(label: str, scalar: float, amp: float, j: int, r: int, res: dict) -> dict:
    t = res["t"]
    row = {"label": label, "scalar": scalar, "amplitude_deg": amp, "repeat": j, "rng_run": r, "res": res,
           "file": f"swd_{label}_run{j:02d}.csv", "valid": res["valid"], "why": res["why"]}
    if "meas" not in res:
        return row
    mm = swd_metrics(t, res["meas"])
    mt = swd_metrics(t, res["true"])
    if mm["skipped"] or mt["skipped"]:  # the 200 ms check skipped the start of the steer
        row["m_alt"] = swd_metrics(t, res["meas"], hold_check=False)
        row["m_true_alt"] = swd_metrics(t, res["true"], hold_check=False)
        row["disp_ground_alt"] = true_displacement(t, res["out"], row["m_true_alt"]["bos"])
    row.update(m=mm, m_true=mt, disp_ground=true_displacement(t, res["out"], mt["bos"]),
               min_load=res["min_load"], min_load_wheel=res["min_load_wheel"],
               roll_max=float(np.degrees(np.abs(res["out"]["roll"]).max())),
               beta_max=float(np.degrees(np.abs(res["out"]["side_slip_angle"]).max())),
               heading_max=float(np.degrees(np.abs(res["out"]["yaw"]).max())),
               vx_end=float(res["true"]["vx"][-1]),
               swa_peak=float(np.abs(res["robot"].swa).max()))
    return row


def run_swd(seed: int, A: float, out_dir: Path | None, repeats: int = REPEATS, verbose: bool = False):
    """The series in order; stops at the first amplitude with a run outside the model's domain."""
    series = amplitude_series(A)
    rows, stop = [], None
    for k, (label, sc, amp) in enumerate(series, start=1):
        group = []
        for j in range(1, repeats + 1):
            t_run = time.perf_counter()
            r = 100 * k + j
            cond, rng = draw_swd(seed, r, amp)
            res = simulate_run(cond, rng, SWD_DURATION)
            row = swd_row(label, sc, amp, j, r, res)
            group.append(row)
            if verbose:
                if "m" in row:
                    m = row["m"]
                    print(
                        f"SWD {row['file']}: {amp:6.2f} deg ({sc:.2f}A) speed at BOS {m['speed_bos_kmh']:.2f} km/h"
                        f"  BOS {m['bos']:.3f} COS {m['cos']:.3f} s  peak {m['peak']:7.2f} deg/s"
                        f"  ratio {100 * m['ratio_100']:6.1f} % / {100 * m['ratio_175']:6.1f} %"
                        f"  disp {m['displacement']:.3f} m (ground {row['disp_ground']:.3f})"
                        f"  min load {row['min_load']:5.0f} N  roll {row['roll_max']:.1f} deg"
                        f"  {'ok' if row['valid'] else 'OUTSIDE: ' + row['why']}"
                        f"  [{time.perf_counter() - t_run:.1f} s]",
                        flush=True,
                    )
                else:
                    print(f"SWD {row['file']}: {amp:6.2f} deg ({sc:.2f}A) OUTSIDE: {row['why']}", flush=True)
        if not all(g["valid"] for g in group):
            stop = {"label": label, "scalar": sc, "amplitude_deg": amp, "rows": group, "index": k}
            break
        rows.extend(group)
        if out_dir is not None:
            for g in group:
                write_csv(out_dir / g["file"], g["res"]["t"], g["res"]["meas"])
    return series, rows, stop


def scan_series(series: list[tuple[str, float, float]], verbose: bool = False) -> list[dict]:
    """Noise-free nominal runs (80.0 km/h, perfect program) over the whole regulation series."""
    out = []
    for label, sc, amp in series:
        t_run = time.perf_counter()
        res = simulate_run(nominal_swd(amp), None, SWD_DURATION)
        row = {"label": label, "scalar": sc, "amplitude_deg": amp, "valid": res["valid"], "why": res["why"]}
        if "true" in res:
            t = res["t"]
            fz = res["out"]["tyre_loads"]
            lifted = fz.min(axis=0) < 0.0
            row.update(
                completed=True,
                min_load=float(fz.min()),
                t_lift=float(t[np.argmax(lifted)]) if lifted.any() else None,
                lift_time=float(lifted.sum() * DT),
                roll_max=float(np.degrees(np.abs(res["out"]["roll"]).max())),
                heading_max=float(np.degrees(np.abs(res["out"]["yaw"]).max())),
                beta_max=float(np.degrees(np.abs(res["out"]["side_slip_angle"]).max())),
                vx_end=float(res["true"]["vx"][-1]),
            )
            try:
                row["m"] = swd_metrics(t, res["true"])
                if row["m"]["skipped"]:  # see (a) in the README: the literal zeroing is meaningless here
                    row["m"] = swd_metrics(t, res["true"], hold_check=False)
                    row["m_flag"] = " (b)"
            except ValueError as e:
                row["m_error"] = str(e)
        else:
            row.update(completed=False, t_fail=res["out"]["t_fail"], state=res["out"]["state"],
                       error=res["out"]["failed"].split(":")[0])
        out.append(row)
        if verbose:
            if row["completed"]:
                rt = row.get("m", {})
                print(
                    f"scan {amp:6.1f} deg ({sc:5.2f}A): min tyre load {row['min_load']:8.0f} N"
                    f" (below zero {row['lift_time']:.2f} s), max roll {row['roll_max']:5.1f} deg,"
                    f" heading {row['heading_max']:6.1f} deg,"
                    f" slip {row['beta_max']:5.1f} deg, ratio {100 * rt.get('ratio_100', float('nan')):6.1f} %"
                    f"  [{time.perf_counter() - t_run:.1f} s]",
                    flush=True,
                )
            else:
                print(f"scan {amp:6.1f} deg ({sc:5.2f}A): {row['why']}  [{time.perf_counter() - t_run:.1f} s]",
                      flush=True)
    return out


def _vehiclemodels_version() -> str:
    from importlib.metadata import version

    return version("commonroad-vehicle-models")


def _pct(x: float) -> str:
    return step._fmt("%.1f", 100.0 * x)


def readme(seed: int, A: float, sis: list[dict], series, rows: list[dict], stop: dict | None, scan,
           runtime: float | None) -> str:
    n_swd = int(round(SWD_DURATION / DT)) + 1
    n_sis = int(round(SIS_DURATION / DT)) + 1
    a_mean_raw = float(np.mean([abs(r["A"]) for r in sis]))
    final = series[-1][2]
    labels = sorted({r["label"] for r in rows}, key=lambda s: [r["scalar"] for r in rows if r["label"] == s][0])
    lines = [
        "# data/sine_with_dwell_80kph -- synthetic sine-with-dwell measurements",
        "",
        "**These data are synthetic.** They stand in for an FMVSS 126 electronic-stability-control test",
        "(49 CFR 571.126: slowly increasing steer S7.6, sine with dwell S7.9, post-processing S7.11, limits",
        "S5.2) of a car **without ESC**, for validating a simulation of that test (ISO 19365).  Do not",
        "edit by hand; regenerate with",
        "",
        "```",
        f".venv/bin/python examples/generate_sine_with_dwell.py --seed {seed}",
        "```",
        "",
        "(needs the optional dependency group `generate`: commonroad-vehicle-models; written with",
        f"version {_vehiclemodels_version()}).  Deterministic: run *r* draws from"
        f" `numpy.random.default_rng([{seed}, r])`",
        "(r = 1..6 for the slowly increasing steer, r = 100 k + j for repeat j of the k-th amplitude);",
        "two runs of the generator give byte-identical files.",
        "",
        "## Test vehicle, coasting, steering robot, sensors",
        "",
        "- Vehicle: the step-steer example's test vehicle: vehiclemodels multibody model (29 states),",
        "  parameter set 1 (`parameters_vehicle1.yaml`, Ford Escort, 1226 kg, GVWR well below 3500 kg, so",
        "  the 1.83 m responsiveness limit applies), lateral tyre offsets p_hy1 = p_vy1 = 0, steering ratio",
        "  18:1, 8 Hz rate-limited steering servo, PI cruise control (`examples/test_vehicle.py`,",
        "  `docs/example.md`).  **No ESC**: the car is passive, so the regulation's criteria are judged on",
        "  a car they were not written for, and nothing here was tuned towards a verdict.",
        "- Slowly increasing steer: cruise control on (the regulation's constant 80 km/h).",
        "- Sine with dwell, coasting (S7.9.2): the cruise control holds the set speed on the straight lead-in",
        "  and **lets go at the start of steer**; from then on the multibody model's acceleration input is",
        "  zero (no drive or brake torque).  The model has no aerodynamic drag, rolling resistance or engine",
        "  braking, so only the tyre forces slow the car; a real car coasting in top gear at 80 km/h loses",
        "  another 0.3-0.4 m/s^2, about 4-5 km/h by COS + 1.75 s, which is not modelled.",
        "  Before the steer the cruise control's output is essentially zero (the model has no drag), so",
        "  the moment of release hardly matters.",
        "- Steering robot (S6.3.4): program = the regulation's profile; per run an amplitude (SIS: ramp-rate)",
        f"  error U({100 * ROBOT_AMP_ERR[0]:+.1f}, {100 * ROBOT_AMP_ERR[1]:+.1f}) %, a time-base (frequency) error",
        f"  U({100 * ROBOT_FREQ_ERR[0]:+.1f}, {100 * ROBOT_FREQ_ERR[1]:+.1f}) % and a dwell error"
        f" U({1000 * ROBOT_DWELL_ERR_S[0]:+.0f}, {1000 * ROBOT_DWELL_ERR_S[1]:+.0f}) ms; the hand wheel follows",
        f"  the program through a position servo with velocity feed-forward ({ROBOT_WN / 2 / math.pi:g} Hz,"
        f" damping {ROBOT_ZETA:g}:",
        "  no lag on the sine, the corners at the start and the end of the steer rounded with a small",
        f"  overshoot) and a {ROBOT_RATE_LIMIT_DPS:g} deg/s rate limit.  Set speed U({SPEED_SET_KMH[0]:g},"
        f" {SPEED_SET_KMH[1]:g}) km/h; straight lead-in",
        f"  U({SWD_LEAD_IN_S[0]:g}, {SWD_LEAD_IN_S[1]:g}) s before the steer"
        f" (SIS: U({SIS_LEAD_IN_S[0]:g}, {SIS_LEAD_IN_S[1]:g}) s before the ramp).",
        "- Sensors: the step-steer generator's (white noise std SWA 0.1 deg, YawRate 0.1 deg/s, Ay",
        "  0.05 m/s^2, vx 0.1 km/h; a constant offset per run and channel, std 0.15 deg, 0.1 deg/s,",
        f"  0.04 m/s^2, 0.1 km/h), plus vy: noise {NOISE['vy']:g} m/s, offset std {OFFSET['vy']:g} m/s.",
        "",
        "## Files and columns",
        "",
        f"- `swd_a<scalar>_run<j>.csv`: sine with dwell at amplitude scalar x A, repeat j; {n_swd} samples",
        f"  ({SWD_DURATION:g} s) at 100 Hz, t from 0 s.  `amplitudes.csv` lists per file the scalar, the commanded",
        "  amplitude (deg), the repeat and the rng run number.",
        f"- `sis/sis_ccw_run01.csv` ... `sis/sis_cw_run03.csv`: the six slowly increasing steer runs; {n_sis} samples",
        f"  ({SIS_DURATION:g} s).",
        "",
        "| column | quantity | unit |",
        "|---|---|---|",
        "| t | time, uniform 0.01 s step from 0 | s |",
        "| SWA | steering-wheel (hand-wheel) angle, + = clockwise (right) | deg |",
        "| YawRate | yaw rate, + = clockwise seen from above | deg/s |",
        "| Ay | lateral acceleration, sprung-mass CG, horizontal frame (roll-compensated), + = right | m/s^2 |",
        "| vx | longitudinal speed (body x-velocity) | km/h |",
        "| vy | lateral velocity of the sprung-mass CG, body frame, + = right | m/s |",
        "",
        "Signs follow SAE J670 as in the other examples; the regulation's clockwise is positive too",
        "(S7.11.6: BOS at +5 deg for a clockwise, -5 deg for a counter-clockwise first half cycle).  Ay is",
        "already what S7.11.3 asks for (at the CG, no roll or sensor-position correction needed).",
        "",
        "## The angle A (slowly increasing steer, S7.6)",
        "",
        f"80 km/h (cruise control), the robot ramps the hand wheel at 13.5 deg/s to {SIS_END_DEG:g} deg"
        " (max |ay| in the table) and",
        f"holds {SIS_HOLD_S:g} s; three runs counter-clockwise, three clockwise.  Per run: SWA filtered at 10 Hz,"
        " Ay at",
        "6 Hz (12-pole phaseless Butterworth, S7.11), both zeroed with the straight lead-in; ay = b0 + b1 SWA",
        f"fitted by least squares over {A_FIT_G[0]:g} g <= |ay| <= {A_FIT_G[1]:g} g"
        " (the regulation says \"utilizing linear",
        "regression\" and gives no range: this generator's choice), A = the angle at 0.3 g, rounded to 0.1 deg.",
        "",
        "| file | direction | speed km/h | A deg | A noise-free deg | fit samples | A with 0.1-0.5 g | 0.15-0.45 g"
        " | 0.25-0.35 g | max \\|ay\\| g | min tyre load N |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in sis:
        al = r["alts"]
        lines.append(
            f"| sis/{r['file']} | {r['direction']} | {r['speed_kmh']:.2f} | {r['A']:+.1f} | {r['A_true']:+.2f}"
            f" | {r['n_fit']} | {al[(0.1, 0.5)]:+.2f} | {al[(0.15, 0.45)]:+.2f} | {al[(0.25, 0.35)]:+.2f}"
            f" | {r['ay_max_g']:.3f} | {r['min_load']:.0f} |"
        )
    lines += [
        "",
        f"Mean of the six |A| = {a_mean_raw:.3f} deg, rounded: **A = {A:.1f} deg**"
        f" (road wheel {A / tv.STEERING_RATIO:.2f} deg).",
        "The 13.5 deg/s ramp is quasi-static: the response lags the hand wheel, which biases A by the lag",
        "times 13.5 deg/s, as in a real test.  A is small next to production cars (28-43 deg are quoted",
        "for ESC research and compliance cars): the test vehicle is nearly neutral-steer at 18:1.",
        "",
        "## Amplitude series and where it stops",
        "",
        f"S7.9.3/S7.9.4 with A = {A:.1f} deg: 6.5A = {6.5 * A:.2f} deg <= 300 deg, so the final run is",
        f"max(6.5A, 270 deg) = {final:.0f} deg and the 0.5A steps continue past 6.5A: {len(series)} amplitudes,",
        f"{series[0][2]:.2f} deg ({series[0][1]:.1f}A) ... {series[-2][2]:.2f} deg ({series[-2][1]:.1f}A),"
        f" {final:.0f} deg.",
        f"Direction: clockwise first only (one of the regulation's two series); {REPEATS} repeats per amplitude.",
        "",
    ]
    if stop is not None:
        lines += [
            f"**The series stops at {stop['amplitude_deg']:.2f} deg ({stop['scalar']:.1f}A): the data cover"
            f" {', '.join(lab.replace('a', '') + 'A' for lab in labels)}** ({len(rows)} files).",
            "The regulation has no such stop; it is a limit of the test vehicle *model*.  vehiclemodels' multibody",
            "model has no wheel lift-off: a tyre's load is its deflection times a stiffness, and when the",
            "deflection would turn negative the tyre pulls the wheel down and keeps producing (reversed) forces,",
            "a wheel glued to the road.  A run is used only if all four tyre loads stay positive over the whole",
            f"file; at {stop['scalar']:.1f}A:",
            "",
        ]
        for g in stop["rows"]:
            lines.append(f"- `{g['file']}` (not written): {g['why'] if not g['valid'] else 'inside the domain'}")
        lines += [
            "",
            "The compact car's soft roll (about 8.5 deg of roll at 1 g in this parameter set) and its CG height",
            "bring the inner wheels to zero load at about 0.9 g.  The noise-free scan below shows what the",
            "model does beyond the stop: from there on its answers are not a car's.",
            "",
        ]
    else:
        lines += ["Every amplitude of the series is inside the model's domain (all tyre loads positive).", ""]
    lines += [
        "## Processing and metrics (this generator's own implementation of S7.11 and S5.2)",
        "",
        "- SWA filtered with a 6th-order Butterworth low-pass at 10 Hz run forwards and backwards (\"12-pole",
        "  phaseless\", -3 dB per pass), yaw rate and Ay likewise at 6 Hz (S7.11.1-S7.11.3).",
        "- Steering rate: central difference of the filtered SWA, 0.1 s centred running average (S7.11.4).",
        "  Zeroing range: the 1.0 s before the first instant |rate| > 75 deg/s that stays above 75 deg/s",
        "  for 200 ms (S7.11.5); SWA, yaw rate and Ay are zeroed by their means over it.",
        "- BOS: filtered, zeroed SWA first reaches +5 deg after the zeroing range, interpolated (S7.11.6).",
        "  COS: the first return of SWA to zero after the dwell, interpolated (S7.11.7).",
        "- Peak: after the SWA's sign change between its first and second peak, the first local extremum",
        "  of the yaw rate with the sign opposite to the initial steer (S7.11.8; S5.2.1: \"the first peak",
        "  value of yaw rate recorded after the steering wheel angle changes sign\").  Ratios: yaw rate at",
        "  COS + 1.000 s and COS + 1.750 s (interpolated) over the peak, signed (negative = the yaw rate has",
        "  swung back past zero, which passes).",
        "- Lateral displacement: Ay integrated twice from BOS (trapezoid, velocity and displacement zero at",
        "  BOS), interpolated at BOS + 1.07 s, + = in the initial steer direction (S7.11.9, S5.2.3).",
        "  \"ground\" = the CG's true distance from its initial straight path, Y(BOS + 1.07 s) - Y(BOS), from",
        "  the noise-free model states (a check of the double integration).",
        f"- Limits: S5.2.1 ratio at 1.00 s <= {100 * RATIO_100_MAX:g} %,"
        f" S5.2.2 at 1.75 s <= {100 * RATIO_175_MAX:g} %,",
        f"  S5.2.3 displacement >= {DISPLACEMENT_MIN_M:g} m at {DISPLACEMENT_FROM_SCALAR:g}A and above"
        " (\"n/a\" below 5A).",
        "- \"noise-free\" columns: the same processing on the run's true signals (no noise, no offsets).",
        "",
        "## Runs",
        "",
        "Metrics from the measured (noisy) files; \"noise-free\" columns from the same run's true signals.",
        "",
        "| file | scalar | commanded deg | speed at BOS km/h | BOS s | COS s | COS-BOS s | peak yaw rate deg/s"
        " | ratio 1.00 s % | ratio 1.75 s % | displacement m | noise-free ratio 1.00 / 1.75 %"
        " | noise-free / ground displacement m | min tyre load N | S5.2.1 | S5.2.2 | S5.2.3 |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    def table_row(r, m, mt, ground, name):
        p1 = "pass" if m["ratio_100"] <= RATIO_100_MAX else "FAIL"
        p2 = "pass" if m["ratio_175"] <= RATIO_175_MAX else "FAIL"
        p3 = (("pass" if m["displacement"] >= DISPLACEMENT_MIN_M else "FAIL")
              if r["scalar"] >= DISPLACEMENT_FROM_SCALAR - 1e-9 else "n/a")
        return (
            f"| {name} | {r['scalar']:.1f} | {r['amplitude_deg']:.2f} | {m['speed_bos_kmh']:.2f} | {m['bos']:.3f}"
            f" | {m['cos']:.3f} | {m['cos'] - m['bos']:.3f} | {m['peak']:.2f} | {_pct(m['ratio_100'])}"
            f" | {_pct(m['ratio_175'])} | {m['displacement']:.3f}"
            f" | {_pct(mt['ratio_100'])} / {_pct(mt['ratio_175'])} | {mt['displacement']:.3f} / {ground:.3f}"
            f" | {r['min_load']:.0f} | {p1} | {p2} | {p3} |"
        )

    for r in rows:
        flag = " (a)" if "m_alt" in r else ""
        lines.append(table_row(r, r["m"], r["m_true"], r["disp_ground"], r["file"] + flag))
    lines += [""]
    flagged = [r for r in rows if "m_alt" in r]
    if flagged:
        m0 = flagged[0]["m"]
        lines += [
            "(a) **The regulation's own zeroing rule fails on these runs.**  At this amplitude the opening steering",
            "rate (2 pi 0.7 Hz x amplitude, at most"
            f" {min(r['amplitude_deg'] for r in flagged) * 2 * math.pi * SWD_FREQ_HZ:.0f} deg/s for the ideal profile;"
            " less after the robot's servo,",
            "the 10 Hz filter and the 0.1 s average) stays above 75 deg/s for less than 200 ms (the ideal profile",
            "needs an amplitude above 26.8 deg for that).  So S7.11.5.1 rejects that instant and takes the next",
            f"one, in the middle of the steer: here the zeroing range ends at {m0['t75']:.2f} s instead of"
            f" {m0['t75_first']:.2f} s, and the SWA moves",
            f"by {m0['zero_swa_span']:.1f} deg inside it.  Zeroing on that range shifts every channel,"
            " BOS is then found on",
            "the way back from the first peak, and the metrics above are the literal, **meaningless** result",
            "(kept as the regulation's answer, e.g. for testing an implementation).  With the 200 ms check",
            "dropped (the zeroing range ending at the first |rate| > 75 deg/s, i.e. 1 s of straight driving):",
            "",
            "| file | scalar | commanded deg | speed at BOS km/h | BOS s | COS s | COS-BOS s | peak yaw rate deg/s"
            " | ratio 1.00 s % | ratio 1.75 s % | displacement m | noise-free ratio 1.00 / 1.75 %"
            " | noise-free / ground displacement m | min tyre load N | S5.2.1 | S5.2.2 | S5.2.3 |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in flagged:
            lines.append(table_row(r, r["m_alt"], r["m_true_alt"], r["disp_ground_alt"], r["file"] + " (b)"))
        lines += ["", "(b) 200 ms check of S7.11.5.1 dropped; not the regulation's procedure.", ""]
    if rows:
        lines += [
            "Peak hand-wheel angle of the robot"
            f" {min(r['swa_peak'] for r in rows):.1f}-{max(r['swa_peak'] for r in rows):.1f} deg;"
            f" max roll {max(r['roll_max'] for r in rows):.1f} deg;"
            f" max side slip {max(r['beta_max'] for r in rows):.2f} deg;"
            f" speed at the file end {min(r['vx_end'] for r in rows):.1f}-{max(r['vx_end'] for r in rows):.1f} km/h.",
        ]
        if max(r["scalar"] for r in rows) < DISPLACEMENT_FROM_SCALAR - 1e-9:
            lines += [
                "No run reaches 5A, so S5.2.3 is never judged: **the data cannot give an FMVSS 126 verdict** (the",
                "series is incomplete); they serve the validation of a model from 1.5A up to the stop.",
            ]
        lines += [""]
    if scan:
        lines += [
            "## Beyond the stop: noise-free scan of the whole series (not written, outside the model's domain)",
            "",
            "Nominal runs: 80.0 km/h, the exact program (no robot errors), no noise.  For orientation only: once a",
            "tyre load is below zero, the numbers are the model's, not a car's.",
            "",
            "| amplitude deg | scalar | result | min tyre load N | time below zero s | max roll deg | max heading deg"
            " | max side slip deg | ratio 1.00 s % | ratio 1.75 s % |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for s in scan:
            if s["completed"]:
                m = s.get("m")
                res = "inside" if s["valid"] else "tyre load < 0"
                fl = s.get("m_flag", "")
                lines.append(
                    f"| {s['amplitude_deg']:.2f} | {s['scalar']:.2f} | {res} | {s['min_load']:.0f}"
                    f" | {s['lift_time']:.2f} | {s['roll_max']:.1f} | {s['heading_max']:.1f} | {s['beta_max']:.1f}"
                    f" | {_pct(m['ratio_100']) + fl if m else '-'} | {_pct(m['ratio_175']) + fl if m else '-'} |"
                )
            else:
                st = s["state"]
                kind = ("rolled over" if abs(st["roll_deg"]) > 45.0 else
                        "spun" if abs(st["heading_deg"]) > 80.0 or st["vx_kmh"] < 10.0 else "diverged")
                lines.append(
                    f"| {s['amplitude_deg']:.2f} | {s['scalar']:.2f} | integration failed at t = {s['t_fail']:.2f} s"
                    f" ({s['error']}), {kind}: roll {st['roll_deg']:.0f} deg, heading {st['heading_deg']:.0f} deg,"
                    f" vx {st['vx_kmh']:.0f} km/h | | | | | | | |"
                )
        lines += [
            "",
            "The steer starts at 1.50 s in these runs (COS at 3.43 s); \"integration failed\": the multibody model",
            "raised (a division by zero once a wheel's speed or the car's forward speed reaches zero) or needed",
            f"more than {MAX_RHS_CALLS} right-hand-side evaluations; the state shown is the last one evaluated.",
        ]
        lines += [""]
    if runtime is not None:
        lines += [f"(Generator runtime on the machine that wrote these files: {runtime:.0f} s.)", ""]
    return "\n".join(lines)


def amplitudes_csv(rows: list[dict]) -> str:
    lines = ["file,scalar,amplitude_deg,repeat,direction,rng_run"]
    for r in rows:
        lines.append(f"{r['file']},{r['scalar']:.2f},{r['amplitude_deg']:.2f},{r['repeat']},cw,{r['rng_run']}")
    return "\n".join(lines) + "\n"


def generate(out_dir: Path, seed: int = SEED, repeats: int = REPEATS, scan: bool = True, verbose: bool = False) -> dict:
    """Write sis/*.csv, swd_*.csv, amplitudes.csv and README.md into out_dir."""
    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    (out_dir / "sis").mkdir(parents=True, exist_ok=True)
    sis = run_sis(seed, verbose)
    for r in sis:
        write_csv(out_dir / "sis" / r["file"], r["res"]["t"], r["res"]["meas"])
    A = round_half_up(float(np.mean([abs(r["A"]) for r in sis])), 1)
    if verbose:
        print(f"A = {A:.1f} deg (mean |A| {np.mean([abs(r['A']) for r in sis]):.3f})", flush=True)
    series, rows, stop = run_swd(seed, A, out_dir, repeats, verbose)
    if verbose and stop is not None:
        print(f"series stops at {stop['amplitude_deg']:.2f} deg ({stop['scalar']:.1f}A)", flush=True)
    sc = scan_series(series, verbose) if scan else []
    (out_dir / "amplitudes.csv").write_text(amplitudes_csv(rows), encoding="utf-8", newline="\n")
    (out_dir / "README.md").write_text(readme(seed, A, sis, series, rows, stop, sc, None), encoding="utf-8",
                                       newline="\n")
    return {"A": A, "sis": sis, "series": series, "rows": rows, "stop": stop, "scan": sc,
            "runtime": time.perf_counter() - t0}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "data" / "sine_with_dwell_80kph")
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--runs", type=int, default=REPEATS, help="repeats per amplitude")
    ap.add_argument("--no-scan", action="store_true", help="skip the noise-free scan of the whole series")
    a = ap.parse_args(argv)
    res = generate(a.out, a.seed, a.runs, scan=not a.no_scan, verbose=True)
    print(f"wrote {len(res['sis'])} SIS runs, {len(res['rows'])} sine-with-dwell runs (A = {res['A']:.1f} deg)"
          f" and README.md to {a.out} in {res['runtime']:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
