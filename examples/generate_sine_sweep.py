"""Generate the bundled example's sine-sweep "measurements" (synthetic, reproducible).

    .venv/bin/python examples/generate_sine_sweep.py            # writes data/sine_sweep_80kph/

The manoeuvre follows the seed's section 4.4.3: 24 runs of 30 s active steering, a logarithmic
sine sweep of the hand-wheel angle from 0.2 Hz to 2 Hz, 80 km/h held by the cruise control, no
steering-wheel stop, the amplitude that gives 4 m/s^2 lateral acceleration in steady-state
cornering at 80 km/h.  The sweep is put in by a (modelled) human driver following a sound file,
so it is imperfect: frequency error, amplitude drift, a human's lag and jitter (``SweepDriver``).
Each file has a short straight lead-in and lead-out (hand wheel at zero) so that the effective
length can be cut at zero crossings, as in the seed's data handling.

The "real car" is the same test vehicle as the step-steer example (examples/test_vehicle.py:
commonroad multibody model, steering ratio, servo, cruise control); the sensor noise model is the
step-steer generator's (imported from examples/generate_step_steer.py, so the two stay the same).

The amplitude is not guessed: ``nominal_amplitude`` drives the noise-free test vehicle on a steady
circle at 80 km/h and corrects the hand-wheel angle by the measured gain until the steady lateral
acceleration is 4 m/s^2 (``test_vehicle.swa_for_steady_lateral_acceleration``), then rounds it to
0.1 deg, the value a test engineer would write into the protocol.

Deterministic: run r draws from numpy.random.default_rng([seed, r]) (seed 4401 by default), so
a run does not depend on how many runs are generated, and running the generator twice gives
byte-identical files.  Requires the optional dependency group ``generate``.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.signal import butter, lfilter


def _load_example(name: str, filename: str):
    """An examples/ module by path under a private name (examples/ is not a package)."""
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, Path(__file__).resolve().with_name(filename))
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


# the step generator loads test_vehicle.py under this same private name, so both share one module
tv = _load_example("_vdspec_example_test_vehicle", "test_vehicle.py")
step = _load_example("_vdspec_example_generate_step_steer", "generate_step_steer.py")

ROOT = Path(__file__).resolve().parents[1]
SEED = 4401  # the seed's section 4.4 (sine sweep), like 7401 (ISO 7401) for the step
N_RUNS = 24
DT = step.DT  # 0.01 s, 100 Hz
COLUMNS = step.COLUMNS  # t, SWA, YawRate, Ay, vx -- the same files as data/step_70kph
NOISE = step.NOISE  # sensor white-noise std, the step generator's
OFFSET = step.OFFSET  # per-run sensor offset std, the step generator's

# the protocol (the "sound file")
SPEED_KMH = 80.0
AY_TARGET = 4.0  # m/s^2, steady-state lateral acceleration that defines the amplitude
F_START, F_END = 0.2, 2.0  # Hz, logarithmic sweep
SWEEP_TIME = 30.0  # s of active steering (the sound file's length)
DURATION = 33.0  # s, length of every file: lead-in + sweep + lead-out
AMPLITUDE_ROUND_DEG = 0.1  # the protocol value is rounded to this

# what varies run to run (uniform ranges)
SPEED_SET_KMH = (78.8, 81.2)  # cruise-control set speed: 80 km/h +- 2 with the sensor offset/noise
LEAD_IN_S = (1.0, 1.5)  # straight driving before the driver starts the sweep
FREQ_BIAS = (-0.02, 0.02)  # driver's constant relative frequency error ...
FREQ_WAVE = (0.0, 0.02)  # ... plus a slow sinusoidal one of this amplitude
FREQ_WAVE_HZ = (0.02, 0.08)  # ... and frequency  -> |frequency error| <= 4 %
AMP_BIAS = (-0.04, 0.04)  # driver's constant relative amplitude error ...
AMP_WAVE = (0.0, 0.03)  # ... plus two slow sinusoids of this amplitude each
AMP_WAVE_HZ = (0.03, 0.15)  # ... and frequency  -> |amplitude error| <= 10 %
DRIVER_LAG_S = (0.08, 0.12)  # first-order lag of the hands behind the intended angle
JITTER_START, JITTER_END = 0.01, 0.03  # jitter std, fraction of the amplitude, at 0.2 Hz and 2 Hz
JITTER_BANDWIDTH_HZ = 3.0  # jitter: white noise through a 2nd-order Butterworth low-pass
JITTER_FADE_S = 0.3  # jitter fades in/out at the start/end of the active steering
FINE_DT = 0.001  # s, grid of the driver model (linear interpolation in between)


def nominal_amplitude(speed_kmh: float = SPEED_KMH, ay_target: float = AY_TARGET, vehicle=None) -> dict:
    """The protocol amplitude: hand-wheel angle (deg) of steady cornering with ay_target at speed_kmh.

    Computed on the noise-free test vehicle (right-hand circle, cruise control on); see
    test_vehicle.swa_for_steady_lateral_acceleration.  ``amplitude_deg`` is the rounded protocol
    value, ``exact_deg`` the converged angle.
    """
    res = tv.swa_for_steady_lateral_acceleration(ay_target, speed_kmh, vehicle)
    exact = math.degrees(res["swa"])
    return {
        "amplitude_deg": round(exact / AMPLITUDE_ROUND_DEG) * AMPLITUDE_ROUND_DEG,
        "exact_deg": exact,
        "response": res["response"],
        "iterations": [(math.degrees(s), ay) for s, ay in res["iterations"]],
    }


def sweep_phase(tau: np.ndarray, f0: float, f1: float, T: float) -> np.ndarray:
    """Phase (rad) of the logarithmic sweep f(tau) = f0 * (f1/f0)**(tau/T), zero at tau = 0."""
    k = math.log(f1 / f0) / T
    return 2.0 * math.pi * f0 * np.expm1(k * tau) / k


@dataclass(frozen=True)
class SweepDriver:
    """The test driver's hand-wheel angle (rad) during a sine sweep, on a fine time grid.

    Intended angle, from the start t_s of the sweep (tau = t - t_s):
        c(t) = A * (1 + b + sum_i d_i sin(2 pi g_i tau + th_i)) * sin(phi(tau))
        phi'(tau) = 2 pi f_nom(tau) * (1 + e0 + e1 sin(2 pi fe tau + the)),
        f_nom(tau) = f0 * (f1/f0)**(tau/T)            (the sound file's log sweep)
    The driver stops at the first zero of sin(phi) after the sound ends (tau = T), i.e. after a
    whole number of half cycles, and then holds the wheel at zero, so the active length varies a
    little from run to run (seed 4.4.3).  Jitter j(t): band-limited white noise (2nd-order
    Butterworth, 3 Hz), std growing with the sweep frequency from 1 % to 3 % of A (a human's
    precision falls at high frequency), faded in/out over 0.3 s at the ends of the sweep.
    The hand-wheel angle is c + j through a first-order lag with time constant tau_h (the human's
    limited bandwidth: at 2 Hz the amplitude falls to 1/sqrt(1 + (2 pi 2 tau_h)^2), about 0.62,
    and the phase lags by about 50 deg for tau_h = 0.1 s).
    """

    t_grid0: float  # first grid time (s)
    swa: np.ndarray  # hand-wheel angle on the grid (rad), lag and jitter included
    intended: np.ndarray  # c(t), the intended angle without jitter and lag (rad)
    t_start: float  # t_s, s
    t_end: float  # end of the active steering (intended angle back at zero), s
    half_cycles: int

    @property
    def signal(self):
        return tv.SampledSignal(self.t_grid0, FINE_DT, self.swa)


def make_driver(cond: dict, rng: np.random.Generator, t_from: float, t_to: float, sweep_time: float) -> SweepDriver:
    n = int(round((t_to - t_from) / FINE_DT)) + 1
    tg = t_from + np.arange(n) * FINE_DT
    tau = tg - cond["t_start"]
    # phase with the driver's slowly varying frequency error
    e = cond["freq_bias"] + cond["freq_wave"] * np.sin(2 * math.pi * cond["freq_wave_hz"] * tau
                                                        + cond["freq_wave_phase"])
    f_nom = F_START * (F_END / F_START) ** (tau / sweep_time)
    dphi = 2.0 * math.pi * f_nom * (1.0 + e)
    active = tau >= 0.0
    phi = np.zeros(n)
    k0 = int(np.argmax(active))
    # trapezoidal integral from tau = 0 (the grid point k0 is at tau ~ 0, up to rounding)
    phi[k0:] = np.concatenate(([0.0], np.cumsum(0.5 * (dphi[k0 + 1 :] + dphi[k0:-1]) * FINE_DT)))
    phi[k0:] += dphi[k0] * tau[k0]  # phi(t_s) = 0 exactly, t_s between grid points
    # stop at the first multiple of pi reached after the sound ends
    k_T = int(np.searchsorted(tau, sweep_time))
    too_short = ValueError(f"duration too short for the sweep (starts at {cond['t_start']:.2f} s,"
                           f" {sweep_time:g} s long)")
    if k_T >= n:
        raise too_short
    m = int(math.ceil(phi[k_T] / math.pi))
    phi_end = m * math.pi
    k_end = int(np.searchsorted(phi[k0:], phi_end)) + k0
    if k_end >= n:
        raise too_short
    t_end = float(np.interp(phi_end, phi[k_end - 1 : k_end + 1], tg[k_end - 1 : k_end + 1]))
    phi_c = np.clip(phi, 0.0, phi_end)
    amp = cond["amplitude"] * (
        1.0
        + cond["amp_bias"]
        + sum(d * np.sin(2 * math.pi * g * tau + th) for d, g, th in cond["amp_waves"])
    )
    on = active & (tg <= t_end)
    intended = np.where(on, amp * np.sin(phi_c), 0.0)
    # jitter: band-limited noise, std rising with the nominal frequency, faded at the ends
    b, a = butter(2, JITTER_BANDWIDTH_HZ, fs=1.0 / FINE_DT)
    w = lfilter(b, a, rng.standard_normal(n))
    w /= w.std()
    level = JITTER_START + (JITTER_END - JITTER_START) * np.clip(tau / sweep_time, 0.0, 1.0)
    fade = np.clip(np.minimum(tau, t_end - tg) / JITTER_FADE_S, 0.0, 1.0)
    fade = np.where(on, 0.5 - 0.5 * np.cos(math.pi * fade), 0.0)
    jitter = cond["amplitude"] * level * fade * w
    # the hands: first-order lag, discretised on the 1 ms grid (y_k = a y_k-1 + (1 - a) u_k)
    alpha = math.exp(-FINE_DT / cond["driver_lag"])
    swa = lfilter([1.0 - alpha], [1.0, -alpha], intended + jitter)
    return SweepDriver(float(tg[0]), swa, intended, float(cond["t_start"]), t_end, m)


def draw_run(seed: int, run: int, amplitude_deg: float) -> tuple[dict, np.random.Generator]:
    """The drawn conditions of one run, and the generator positioned for the jitter and noise."""
    rng = np.random.default_rng([seed, run])
    u = rng.uniform
    cond = {
        "speed_kmh": u(*SPEED_SET_KMH),
        "t_start": u(*LEAD_IN_S),
        "amplitude": math.radians(amplitude_deg),
        "freq_bias": u(*FREQ_BIAS),
        "freq_wave": u(*FREQ_WAVE),
        "freq_wave_hz": u(*FREQ_WAVE_HZ),
        "freq_wave_phase": u(0.0, 2.0 * math.pi),
        "amp_bias": u(*AMP_BIAS),
        "amp_waves": tuple((u(*AMP_WAVE), u(*AMP_WAVE_HZ), u(0.0, 2.0 * math.pi)) for _ in range(2)),
        "driver_lag": u(*DRIVER_LAG_S),
        "offset": {k: rng.normal(0.0, s) for k, s in OFFSET.items()},
    }
    return cond, rng


def simulate_run(
    vehicle, cond: dict, rng: np.random.Generator, duration: float = DURATION, sweep_time: float = SWEEP_TIME
) -> dict:
    n = int(round(duration / DT)) + 1
    t = np.arange(n) * DT
    driver = make_driver(cond, rng, -vehicle.config.settle_time, duration + DT, sweep_time)
    if driver.t_end > duration - 0.5:
        raise ValueError(f"duration {duration:g} s too short for the sweep (ends at {driver.t_end:.2f} s)")
    out = vehicle.simulate(t, driver.signal, cond["speed_kmh"] / 3.6)
    true = {
        "SWA": np.degrees(out["steering_wheel_angle"]),
        "YawRate": np.degrees(out["yaw_rate"]),
        "Ay": out["lateral_acceleration"],
        "vx": out["speed"] * 3.6,
    }
    meas = {k: true[k] + cond["offset"][k] + rng.normal(0.0, NOISE[k], n) for k in true}
    return {"t": t, "true": true, "meas": meas, "out": out, "driver": driver}


def _signed(v: float, nd: int = 3) -> str:
    s = f"{v:+.{nd}f}"
    return s if float(s) != 0.0 else f"{0.0:.{nd}f}"  # no "-0.000"


def _half_cycle_peaks(t: np.ndarray, x: np.ndarray, t0: float, t1: float) -> np.ndarray:
    """|x| at its extreme in each half cycle (between sign changes) fully inside [t0, t1]."""
    m = (t >= t0) & (t <= t1)
    xx = x[m]
    s = np.signbit(xx)
    cuts = np.flatnonzero(s[1:] != s[:-1]) + 1
    return np.array([np.abs(xx[a:b]).max() for a, b in zip(cuts[:-1], cuts[1:], strict=True) if b - a > 1])


def zero_crossing_cut(t: np.ndarray, swa: np.ndarray, lead: float = 0.9, min_peak: float = 5.0) -> tuple[float, float]:
    """Effective length as in the seed's 4.4.2/4.4.3, on a measured SWA (deg): from the last zero
    crossing before the first maximum to the first zero crossing after the last maximum.

    Zero: the median over the lead-in (t < ``lead``); maxima: extrema of the 5-sample moving average
    with |SWA| > ``min_peak``; crossings: sign changes of the unsmoothed signal."""
    x = swa - np.median(swa[t < lead])
    xs = np.convolve(x, np.ones(5) / 5, mode="same")
    d = np.diff(xs)
    ext = np.flatnonzero(d[:-1] * d[1:] < 0) + 1
    big = ext[np.abs(xs[ext]) > min_peak]
    s = np.signbit(x)
    zc = np.flatnonzero(s[1:] != s[:-1])
    before, after = zc[zc < big[0]], zc[zc > big[-1]]
    return float(t[before[-1]]), float(t[after[0]]) if len(after) else float("nan")


def summarize(name: str, res: dict, cond: dict, low_window: float = 8.0) -> dict:
    t, meas, true, drv = res["t"], res["meas"], res["true"], res["driver"]
    t0, t1 = drv.t_start, drv.t_start + low_window  # 0.2 ... 0.36 Hz
    swa_pk = _half_cycle_peaks(t, true["SWA"], t0, t1)
    ay_pk = _half_cycle_peaks(t, true["Ay"], t0, t1)
    cut = zero_crossing_cut(t, meas["SWA"])
    return {
        "run": name,
        "speed_set_kmh": cond["speed_kmh"],
        "speed_kmh": float(meas["vx"].mean()),
        "speed_min_kmh": float(true["vx"].min()),
        "speed_max_kmh": float(true["vx"].max()),
        "t_start": drv.t_start,
        "t_end": drv.t_end,
        "half_cycles": drv.half_cycles,
        "cut_start": cut[0],
        "cut_end": cut[1],
        "freq_bias": cond["freq_bias"],
        "amp_bias": cond["amp_bias"],
        "driver_lag": cond["driver_lag"],
        "swa_peak_deg": float(np.abs(true["SWA"]).max()),
        "swa_low_deg": float(np.median(swa_pk)),
        "ay_low": float(np.median(ay_pk)),
        "ay_peak": float(np.abs(meas["Ay"]).max()),
        "ay_peak_true": float(np.abs(true["Ay"]).max()),
        "yaw_rate_peak_dps": float(np.abs(true["YawRate"]).max()),
    }


def readme(seed: int, rows: list[dict], duration: float, sweep_time: float, amp: dict, config) -> str:
    n = int(round(duration / DT)) + 1
    resp = amp["response"]
    lines = [
        "# data/sine_sweep_80kph -- synthetic sine-sweep measurements",
        "",
        "**These data are synthetic.** They stand in for the 24 test-track runs of the seed's section",
        "4.4.3 (logarithmic sine sweep of the hand-wheel angle, 0.2-2 Hz, 30 s of active steering,",
        "80 km/h with cruise control, no steering-wheel stop, the amplitude that gives 4 m/s^2 in",
        "steady-state cornering).  Do not edit by hand; regenerate with",
        "",
        "```",
        f".venv/bin/python examples/generate_sine_sweep.py --seed {seed} --runs {len(rows)} --duration {duration:g}"
        + (f" --sweep-time {sweep_time:g}" if sweep_time != SWEEP_TIME else ""),
        "```",
        "",
        "(needs the optional dependency group `generate`: commonroad-vehicle-models; written with",
        f"version {step._vehiclemodels_version()}).  Deterministic: run *r* draws from",
        f"`numpy.random.default_rng([{seed}, r])`; two runs of the generator give byte-identical files.",
        "",
        "## Test vehicle, amplitude, driver, sensors",
        "",
        "- Vehicle: the step-steer example's test vehicle: vehiclemodels multibody model (29 states),",
        f"  parameter set {config.vehicle_id} (`parameters_vehicle1.yaml`, Ford Escort), lateral tyre offsets",
        f"  p_hy1 = p_vy1 = 0, steering ratio {config.steering_ratio:g}:1, 8 Hz rate-limited steering servo,",
        "  PI cruise control (`examples/test_vehicle.py`, `docs/example.md`).",
        f"- Amplitude: **{amp['amplitude_deg']:.1f} deg** hand-wheel angle, computed, not chosen: the noise-free",
        f"  test vehicle driven on a steady right-hand circle at {SPEED_KMH:g} km/h (cruise control on), the",
        "  hand-wheel angle corrected by the measured gain until the steady lateral acceleration is",
        f"  {AY_TARGET:g} m/s^2 (`test_vehicle.swa_for_steady_lateral_acceleration`): {amp['exact_deg']:.3f} deg gives",
        f"  {resp['lateral_acceleration']:.4f} m/s^2 (yaw rate {math.degrees(resp['yaw_rate']):.3f} deg/s,"
        " road-wheel angle"
        f" {math.degrees(resp['road_wheel_angle']):.3f} deg,",
        f"  roll {math.degrees(abs(resp['roll_angle'])):.2f} deg), rounded to 0.1 deg for the protocol."
        "  The seed's car needed 35 deg.",
        f"- Sweep (the \"sound file\"): f(tau) = {F_START:g} Hz * {F_END / F_START:g}^(tau / {sweep_time:g} s),"
        " phase 0 at the start, first",
        "  half cycle to the **right** (positive SWA, SAE J670 axes as in data/step_70kph).",
        "- Driver (varies run to run):",
        f"  - set speed U{SPEED_SET_KMH} km/h; straight lead-in: the sweep starts at U{LEAD_IN_S} s;",
        "  - frequency error: relative U(-0.02, 0.02) plus a slow sinusoid of amplitude U(0, 0.02) and",
        "    frequency U(0.02, 0.08) Hz (|error| <= 4 %); the phase error accumulates, and the driver",
        "    stops at the first zero crossing after the 30 s of the sound, so the active length is",
        "    30.0-30.3 s and the number of half cycles differs between runs;",
        "  - amplitude drift: relative U(-0.04, 0.04) plus two slow sinusoids, amplitude U(0, 0.03) each,",
        "    frequency U(0.03, 0.15) Hz (|drift| <= 10 %);",
        "  - the hands follow the intended angle through a first-order lag, time constant U(0.08, 0.12) s:",
        "    at 2 Hz the hand-wheel amplitude is down to 0.55-0.71 of the intended one and lags by",
        "    45-56 deg (at 0.2 Hz: 0.99, 6-9 deg).  This shapes only the input; the vehicle's response",
        "    to the measured SWA is not affected;",
        "  - jitter: white noise through a 2nd-order Butterworth low-pass (3 Hz), std rising linearly",
        "    with time from 1 % to 3 % of the amplitude (about 0.2 to 0.7 deg), faded in and out over",
        "    0.3 s at the ends of the sweep, added before the lag;",
        "  - before and after the sweep the hand wheel is held at zero (the lead-out is at least 1.2 s).",
        "- Sensors (the step-steer generator's model): white noise (std) SWA 0.1 deg, YawRate 0.1 deg/s,",
        "  Ay 0.05 m/s^2, vx 0.1 km/h; a constant offset per run and channel, normal with std 0.15 deg,",
        "  0.1 deg/s, 0.04 m/s^2, 0.1 km/h.",
        "",
        "## Files and columns",
        "",
        f"`run01.csv` ... `run{len(rows):02d}.csv`: one header line, comma separated, {n} samples at 100 Hz",
        f"({duration:g} s), t from 0 s.  Same columns, units and formats as data/step_70kph:",
        "",
        "| column | quantity | unit |",
        "|---|---|---|",
        "| t | time, uniform 0.01 s step from 0 | s |",
        "| SWA | steering-wheel (hand-wheel) angle | deg |",
        "| YawRate | yaw rate | deg/s |",
        "| Ay | lateral acceleration, sprung-mass CG, horizontal frame (roll-compensated) | m/s^2 |",
        "| vx | longitudinal speed (body x-velocity) | km/h |",
        "",
        "## Runs",
        "",
        "Sweep start and end: the driver's intended angle leaves and returns to zero (noise-free; the",
        "measured SWA lags by about 0.1 s and carries the sensor offset).  Low-frequency amplitudes: median",
        "of the half-cycle peaks of the noise-free SWA and Ay over the first 8 s of the sweep",
        "(0.2-0.36 Hz).  Peak Ay: largest |Ay| of the measured file.  Mean speed: measured, whole file.",
        "Cut: the effective length by the seed's rule (4.4.2, 4.4.3), on the measured SWA: from the last",
        "zero crossing before the first maximum to the first zero crossing after the last maximum",
        "(`zero_crossing_cut`: zero = lead-in median, maxima = extrema above 5 deg).  After the driver",
        "stops, his lag lets the wheel settle to zero within about 0.5 s, so the cut ends a little later",
        "than the intended angle.",
        "",
        "| run | set speed km/h | mean speed km/h | sweep start s | sweep end s | half cycles | cut s | cut length s"
        " | freq. error | amp. error | lag s | SWA low-f deg | Ay low-f m/s^2 | peak SWA deg | peak Ay m/s^2 |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['run']} | {r['speed_set_kmh']:.2f} | {r['speed_kmh']:.2f} | {r['t_start']:.3f} | {r['t_end']:.3f}"
            f" | {r['half_cycles']} | {r['cut_start']:.2f}-{r['cut_end']:.2f} | {r['cut_end'] - r['cut_start']:.2f}"
            f" | {_signed(r['freq_bias'])} | {_signed(r['amp_bias'])} | {r['driver_lag']:.3f}"
            f" | {r['swa_low_deg']:.2f} | {r['ay_low']:.3f} | {r['swa_peak_deg']:.2f} | {r['ay_peak']:.3f} |"
        )
    lo = np.array([r["ay_low"] for r in rows])
    sw = np.array([r["swa_low_deg"] for r in rows])
    gain = lo / sw / (AY_TARGET / amp["exact_deg"])
    sp = np.array([r["speed_kmh"] for r in rows])
    cl = np.array([r["cut_end"] - r["cut_start"] for r in rows])
    lines += [
        "",
        f"Cut lengths {cl.min():.2f}-{cl.max():.2f} s; the cuts lie within {min(r['cut_start'] for r in rows):.2f}-"
        f"{max(r['cut_end'] for r in rows):.2f} s of the files.",
        f"Mean speed {sp.min():.2f}-{sp.max():.2f} km/h.  Ay low-f: mean {lo.mean():.3f} m/s^2"
        f" ({lo.min():.3f}-{lo.max():.3f}),",
        f"below {AY_TARGET:g} m/s^2 for two reasons.  (1) The hand-wheel amplitude: SWA low-f averages"
        f" {sw.mean():.2f} deg,",
        f"{(1 - sw.mean() / amp['amplitude_deg']) * 100:.1f} % below {amp['amplitude_deg']:.1f} deg"
        " (the driver's lag takes about 1 %, the drawn",
        "amplitude errors and drift the rest).  (2) At 0.2-0.36 Hz the test vehicle's Ay/SWA gain is already",
        "below its steady-state value: (Ay low-f / SWA low-f) / (4 m/s^2 / "
        f"{amp['exact_deg']:.3f} deg) = {gain.mean():.3f} on average ({gain.min():.3f}-{gain.max():.3f},"
        " with the speed spread).",
    ]
    return "\n".join(lines) + "\n"


def generate(
    out_dir: Path,
    n_runs: int = N_RUNS,
    seed: int = SEED,
    duration: float = DURATION,
    sweep_time: float = SWEEP_TIME,
    amplitude_deg: float | None = None,
    runs: list[int] | None = None,
    write_readme: bool = True,
    verbose: bool = False,
) -> list[dict]:
    """Write run01.csv ... (and README.md) into out_dir; return the per-run summaries.

    ``runs`` selects run numbers (default 1..n_runs); a run's content depends only on seed, its
    number, duration, sweep_time and the amplitude.  ``amplitude_deg`` None computes the protocol
    amplitude (``nominal_amplitude``, about 2.5 s).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    config = tv.TestVehicleConfig()
    vehicle = tv.TestVehicle(config)
    if amplitude_deg is None:
        amp = nominal_amplitude(vehicle=vehicle)
        if verbose:
            its = ", ".join(f"{s:.3f} deg -> {a:.4f} m/s^2" for s, a in amp["iterations"])
            print(f"amplitude: steady circle at {SPEED_KMH:g} km/h: {its};"
                  f" protocol amplitude {amp['amplitude_deg']:.1f} deg")
    else:
        amp = {"amplitude_deg": float(amplitude_deg), "exact_deg": float("nan"), "response": None, "iterations": []}
    rows = []
    for i in runs if runs is not None else range(1, n_runs + 1):
        t_run = time.perf_counter()
        cond, rng = draw_run(seed, i, amp["amplitude_deg"])
        res = simulate_run(vehicle, cond, rng, duration, sweep_time)
        name = f"run{i:02d}"
        step.write_csv(out_dir / f"{name}.csv", res["t"], res["meas"])
        row = summarize(name, res, cond, low_window=min(8.0, sweep_time))
        rows.append(row)
        if verbose:
            print(
                f"{name}: speed {row['speed_kmh']:6.2f} km/h (set {row['speed_set_kmh']:.2f}, true"
                f" {row['speed_min_kmh']:.2f}-{row['speed_max_kmh']:.2f})  amplitude {amp['amplitude_deg']:.1f} deg"
                f" x (1 {row['amp_bias']:+.3f}): SWA low-f {row['swa_low_deg']:5.2f} deg,"
                f" peak {row['swa_peak_deg']:5.2f} deg"
                f"  Ay low-f {row['ay_low']:.3f}, peak {row['ay_peak']:.3f} m/s^2 (true {row['ay_peak_true']:.3f})"
                f"  sweep {row['t_start']:.2f}-{row['t_end']:.2f} s ({row['half_cycles']} half cycles,"
                f" cut {row['cut_start']:.2f}-{row['cut_end']:.2f} s)"
                f"  [{time.perf_counter() - t_run:.1f} s]",
                flush=True,
            )
    if write_readme and amp["response"] is not None:
        (out_dir / "README.md").write_text(
            readme(seed, rows, duration, sweep_time, amp, config), encoding="utf-8", newline="\n"
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "data" / "sine_sweep_80kph")
    ap.add_argument("--runs", type=int, default=N_RUNS)
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--duration", type=float, default=DURATION, help="file length, s")
    ap.add_argument("--sweep-time", type=float, default=SWEEP_TIME, help="active steering (sound file), s")
    a = ap.parse_args(argv)
    t_start = time.perf_counter()
    rows = generate(a.out, a.runs, a.seed, a.duration, a.sweep_time, verbose=True)
    print(f"wrote {len(rows)} runs and README.md to {a.out} in {time.perf_counter() - t_start:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
