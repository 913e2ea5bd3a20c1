"""Sample-rate and time-shift invariance (issue 12, item 9) of the double lane change (ISO 3888-1,
seed 4.5.1), the ISO 4138 steady-state circular and the FMVSS 126 sine with dwell.

The same physical run is sampled at 50, 100, 200, 500 and 1000 Hz and, in the hypothesis tests,
moved by a physical delay (the maneuver starts later in the record, so the sampling grid and the
sliding test intervals meet it at another phase) and by an offset of the time stamps. The
runs accepted (every detector finds its points) must be the same, times must agree with the
1 kHz record of the unshifted run, shifted, within one sample period of the coarser grid, and
values within the interpolation error of the coarser grid plus a share of the noise.

"The same physical run": every signal is a function of continuous time, evaluated at the sample
times. Steering and speed are analytic; the vehicle's responses are simulated once at 1 kHz
and decimated (1000 Hz is a multiple of every rate, so no interpolation); the noise is a sum of
48 sines of random frequency below 20 Hz (12 Hz for the 25 Hz circular data), so it is the same
signal at every rate and resolved by the 50 Hz grid, with the bundled data's levels. The bundled
runs are used as measured (the loader's linear interpolation, the case the issue reports: 2 of 8
lane-change runs had no entry steady state at 1 kHz) and, for the comparison of values, after a
20 Hz zero-phase low-pass (below the 25 Hz Nyquist frequency of 50 Hz, so every grid holds the
same signal).

Tolerances (why they are what they are):

* times: one sample period of the coarser grid (its quantisation), except the ends of
  intervals made of sliding test intervals (entry steady state, quasi-steady points), below;
* values: ``a (2 pi f dt)**2 / 8``, the linear-interpolation error of a sine of amplitude a at
  frequency f on the coarser grid, plus half the noise's standard deviation (a parabola fit or
  a mean over a few tenths of a second sees a different sampling of the same noise; measured up
  to 0.25 sigma);
* the entry steady state A: within 0.5 noise sigma. Its interval is the first union of the 1 s
  test intervals (started every 0.1 s from the record's start) that pass the seed's t-test; a
  test interval whose half means differ by nearly the bound can pass on one grid and fail on
  another (the sample means of one signal differ by O(dt) between grids), and a delay moves the
  test intervals against the signal, so the interval may gain or lose whole test intervals, or
  be another stretch of the straight (in about a quarter of the delayed examples). Only its
  place before the first wave is checked; the level A, which is what the analysis uses, moves
  by far less than the noise. For the same reason the middle portion's shape label ("steady"
  when a flat steady test interval fits between B and C) can differ for a middle about as long
  as the 1 s test interval (the generator draws 0.8-1.3 s); the split does not depend on it
  while the 50 % times exist;
* quasi-steady points (ISO 4138): a point ends where a test interval or the speed's 2 s slope
  ends, a sample on each grid: one sample of each grid for its first sample and for the end of
  its last sample's period (a point is ``ceil(2 s / dt)`` samples). A delay moves the 2 s test
  intervals (started every 0.1 s from the record's start) against the holds, and the first one
  that sees the next speed change starting is a marginal decision: the delayed run's points
  may end some tenths of a second earlier or later in the same hold (measured up to 0.37 s), so
  there they are checked to be the same hold (overlapping by more than half a point), and
  their means and the characteristic values as everywhere.

Measured (this file's examples, worst case over rates, in coarser-grid samples or noise sigma):
lane change points <= 0.05 dt, output extremum times <= 0.3 dt, lags <= 0.01 dt, values <= 0.25
sigma; sine with dwell events <= 0.3 dt, zeroing end <= 0.9 dt, ratios <= 1e-3; steady-state
circular spans <= 1.2 dt, characteristic values <= 3e-4 relative.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import synthetic_lane_change as slc
import synthetic_sine_with_dwell as sswd
import synthetic_steady_state_circular as ssc
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

from vdspec.data import Run, load_runs
from vdspec.errors import AnalysisError
from vdspec.maneuvers.lane_change import pipeline as lcp
from vdspec.maneuvers.lane_change.signals import lane_change_points, reference_points
from vdspec.maneuvers.sine_with_dwell import metrics as swdm
from vdspec.maneuvers.sine_with_dwell import pipeline as swdp
from vdspec.maneuvers.sine_with_dwell import swd_profile
from vdspec.maneuvers.sine_with_dwell.signals import Processing
from vdspec.maneuvers.steady_state_circular import characteristics as ch
from vdspec.maneuvers.steady_state_circular import pipeline as sscp
from vdspec.project import VEHICLE as SWD_VEHICLE
from vdspec.signals.filters import lowpass
from vdspec.spec import load_spec

ROOT = Path(__file__).resolve().parents[1]
RATES = (50, 100, 200, 500, 1000)
FINE = 1000  # Hz: the reference grid, a multiple of every rate
# few examples (each samples a run five times, up to 40 s at 1 kHz); no shrinking: a failing
# example is reported as drawn (shrinking such examples takes minutes)
SETTINGS = settings(max_examples=4, deadline=None, derandomize=True, phases=(Phase.explicit, Phase.generate),
                    suppress_health_check=[HealthCheck.too_slow])
DELAYS = st.floats(0.0, 0.5)  # s: the maneuver starts this much later in the record
OFFSETS = st.floats(-100.0, 1.0e4)  # s: added to the time stamps (absolute clocks)


def band_noise(rng: np.random.Generator, sigma: float, fmax: float = 20.0, n: int = 48):
    """Noise as a function of continuous time: n sines of random frequency in (0, fmax) and random
    phase; standard deviation sigma."""
    f = rng.uniform(0.0, fmax, n)
    phase = rng.uniform(0.0, 2.0 * np.pi, n)
    amp = sigma * math.sqrt(2.0 / n)
    return lambda t: (amp * np.sin(2.0 * np.pi * np.outer(t, f) + phase)).sum(axis=1)


def grid(fs: int, duration: float) -> np.ndarray:
    return np.arange(int(round(duration * fs)) + 1) / fs


def sine_interp_error(amplitude: float, freq: float, dt: float) -> float:
    """Largest error of linear interpolation of ``amplitude sin(2 pi freq t)`` on a grid dt."""
    return amplitude * (2.0 * np.pi * freq * dt) ** 2 / 8.0


def near(got: float, want: float, tol: float) -> bool:
    return bool(abs(got - want) <= tol)


# --------------------------------------------------------------------------------------------
# double lane change (seed 4.5.1)

LC_ANALYSIS = {"steady_state": {"window": 1.0, "increment": 0.1, "confidence": 0.95},
               "wave_fraction": 0.3, "alignment": "a", "max_lag": 0.5}
LC_K, LC_DELAY, LC_VX = 0.4, 0.12, 16.7  # yaw gain 1/s (peaks near the bundled 28 deg/s), s, m/s
LC_NOISE = {"u": math.radians(0.1), "r": math.radians(0.1), "ay": 0.05}  # the bundled sensors'


class LaneChangeRun:
    """Steering of two one-period sine waves (``synthetic_lane_change.steering``, the bundled
    generator's shapes and draws), yaw rate ``K u(t - delay)``, ay = vx r, band-limited noise and
    a small entry offset of the steering."""

    def __init__(self, seed: int):
        rng = np.random.default_rng([12, 9, seed])
        self.cond = slc.draw(rng)
        self.noise = {k: band_noise(rng, s) for k, s in LC_NOISE.items()}
        self.level = math.radians(rng.uniform(-0.5, 0.5))
        self.f_max = max(self.cond["f1"], self.cond["f2"])
        self.a_max = max(self.cond["a1"], self.cond["a2"])

    def sample(self, fs: int, delay: float = 0.0, offset: float = 0.0, duration: float = 12.0) -> Run:
        t = grid(fs, duration)
        tp = t - delay  # physical time of the maneuver
        u = slc.steering(tp, **self.cond)[0]
        r = LC_K * slc.steering(tp - LC_DELAY, **self.cond)[0]
        sig = {"steering_wheel_angle": self.level + u + self.noise["u"](tp),
               "yaw_rate": r + self.noise["r"](tp), "lateral_acceleration": LC_VX * r + self.noise["ay"](tp)}
        return Run(name="run", path=Path("run.csv"), t=t + offset, signals=sig)

    def tol_u(self, dt: float) -> float:
        return sine_interp_error(self.a_max, self.f_max, dt) + 0.5 * LC_NOISE["u"]

    def tol_y(self, signal: str, dt: float) -> float:
        scale, key = (LC_K, "r") if signal == "yaw_rate" else (LC_K * LC_VX, "ay")
        return sine_interp_error(scale * self.a_max, self.f_max, dt) + 0.5 * LC_NOISE[key]


def lane_change_result(run: Run) -> dict:
    """Points, both alignments' reference points and every output's metrics, as the pipeline
    finds them (`prepare_run`, `_run_metrics`: the noise floors from the entry state)."""
    prep = lcp.prepare_run(run, LC_ANALYSIS)
    u = run.signals["steering_wheel_angle"]
    return {"points": prep.points, "refs_a": prep.refs,
            "refs_b": reference_points(run.t, u, prep.points, "b"),
            "metrics": {s: lcp._run_metrics(prep, u, run.signals[s], LC_ANALYSIS["max_lag"])
                        for s in ("yaw_rate", "lateral_acceleration")}}


def assert_lane_change_agrees(got: dict, ref: dict, dt: float, shift: float, run: LaneChangeRun,
                              where: str) -> None:
    p, q = got["points"], ref["points"]
    # the entry steady state: the same level, on the straight before the first wave (module doc)
    assert near(p.a, q.a, 0.5 * LC_NOISE["u"]), (where, p.entry, q.entry)
    assert p.entry.t_end - shift < q.extrema_t[0] and q.entry.t_end < q.extrema_t[0], (where, p.entry)
    # the split's rule (the middle's shape label is not compared: a middle about as long as the
    # test interval is "steady" when one test interval fits into it and passes; module doc)
    assert p.split_rule == q.split_rule, (where, p.split_rule, q.split_rule)
    times = {"extrema": (p.extrema_t, q.extrema_t), "descend/ascend": ((p.t_descend, p.t_ascend),
                                                                       (q.t_descend, q.t_ascend)),
             "split/exit": ((p.split, p.t_exit), (q.split, q.t_exit)),
             "refs a": (got["refs_a"], ref["refs_a"]), "refs b": (got["refs_b"], ref["refs_b"])}
    for what, (a, b) in times.items():
        np.testing.assert_allclose(np.subtract(a, shift), b, atol=dt, rtol=0, err_msg=f"{where}: {what}")
    np.testing.assert_allclose(p.extrema_value, q.extrema_value, atol=run.tol_u(dt), rtol=0,
                               err_msg=f"{where}: extremum values of the steering")
    for s, m in got["metrics"].items():
        r = ref["metrics"][s]
        tol_y = run.tol_y(s, dt)
        for k in ("lag", "lag_1", "lag_2", *(f"extremum_time_{i}" for i in range(1, 5))):
            assert near(m[k], r[k], dt), (where, s, k, m[k], r[k])  # relative times: no shift
        for i in range(1, 5):
            k = f"extremum_value_{i}"
            assert near(m[k], r[k], tol_y), (where, s, k, m[k], r[k])
        for i in (1, 2):
            k = f"peak_ratio_{i}"
            peak = max(abs(r[f"extremum_value_{2 * i - 1}"]), abs(r[f"extremum_value_{2 * i}"]))
            rel = tol_y / peak + run.tol_u(dt) / run.a_max
            assert near(m[k] / r[k], 1.0, rel), (where, s, k, m[k], r[k])


@SETTINGS
@given(seed=st.integers(0, 2**16), delay=DELAYS, offset=OFFSETS)
def test_lane_change_points_and_metrics_are_the_same_at_every_rate_and_shift(seed, delay, offset):
    """Every rate finds the entry state, the four extrema, the split and both alignments' reference
    points of the same run, and the same lags, extrema and peak ratios of yaw rate and lateral
    acceleration, delayed and with shifted time stamps as well."""
    run = LaneChangeRun(seed)
    ref = lane_change_result(run.sample(FINE))
    for fs in RATES:
        got = lane_change_result(run.sample(fs, delay, offset))
        assert_lane_change_agrees(got, ref, 1.0 / fs, delay + offset, run, f"{fs} Hz")


def _bundled(maneuver_id: str):
    spec = load_spec(ROOT / "requirements" / "compact_car.yaml")
    return next(m for m in spec.maneuvers if m.id == maneuver_id)


def test_the_bundled_lane_change_runs_all_pass_at_every_rate():
    """The issue's case: the bundled runs resampled by the loader (linear interpolation) to 1 kHz
    lost 2 of 8 runs ("no entry steady state"). The cause, kept here: the seed's literal count of
    independent values (every sample) narrows the bounds of eq. 4.2 with sqrt(rate)."""
    m = _bundled("DLC-60")
    analysis = dict(m.analysis)
    for fs in RATES:
        runs = load_runs(m, 1.0 / fs)
        assert len(runs) == 8
        for r in runs:
            lcp.prepare_run(r, analysis)  # raises for a run whose points are not found
    literal = 0
    for r in load_runs(m, 1.0 / FINE):
        try:
            lane_change_points(r.t, r.signals["steering_wheel_angle"], independent=None)
        except AnalysisError as exc:
            assert "no entry steady state" in exc.message
            literal += 1
    assert literal == 2


def _lowpassed(run: Run, fs: int, cutoff: float = 20.0) -> Run:
    """A bundled run as a band-limited physical signal (20 Hz zero-phase low-pass on its 100 Hz
    samples), linearly interpolated onto the fs grid."""
    dt0 = float(run.t[1] - run.t[0])
    t = run.t[0] + grid(fs, float(run.t[-1] - run.t[0]))
    return Run(run.name, run.path, t, {s: np.interp(t, run.t, lowpass(y, dt0, cutoff, 4))
                                       for s, y in run.signals.items()})


def test_the_bundled_lane_change_metrics_agree_at_every_rate():
    m = _bundled("DLC-60")  # its analysis settings are LC_ANALYSIS
    noise = {"yaw_rate": math.radians(0.1), "lateral_acceleration": 0.05}  # data README: sensors
    for base in load_runs(m, 0.01)[::2]:  # four of the eight runs (time)
        ref = lane_change_result(_lowpassed(base, FINE))
        for fs in RATES:
            got = lane_change_result(_lowpassed(base, fs))
            dt = 1.0 / fs
            p, q = got["points"], ref["points"]
            np.testing.assert_allclose(p.extrema_t, q.extrema_t, atol=dt, rtol=0)
            np.testing.assert_allclose((p.split, *got["refs_a"], *got["refs_b"]),
                                       (q.split, *ref["refs_a"], *ref["refs_b"]), atol=dt, rtol=0)
            for s, mm in got["metrics"].items():
                rr = ref["metrics"][s]
                for k in ("lag_1", "lag_2", *(f"extremum_time_{i}" for i in range(1, 5))):
                    assert near(mm[k], rr[k], dt), (base.name, fs, s, k)
                for i in range(1, 5):
                    k = f"extremum_value_{i}"
                    tol = sine_interp_error(abs(rr[k]), 0.55, dt) + 0.5 * noise[s]
                    assert near(mm[k], rr[k], tol), (base.name, fs, s, k, mm[k], rr[k])


# --------------------------------------------------------------------------------------------
# ISO 4138 steady-state circular driving (quasi-steady detection: seed 4.3.2)

SSC_ANALYSIS = {"method": "constant-radius", "procedure": "discrete", "wheelbase": 2.6,
                "steering_ratio": 16.0, "radius": 100.0, "ackermann": "curvature", "zero_window": (0.0, 2.5),
                "ay_min": 0.2, "bin_width": 0.5, "point_duration": 2.0,
                "steady_state": {"window": 2.0, "increment": 0.1, "confidence": 0.95},
                "quasi_steady": {"max_ay_rate": 0.2, "max_speed_rate": 0.3, "hold_speed_rate": 0.05,
                                 "hold_speed_tolerance": 0.5 / 3.6}}
SSC_LEVELS = (1.0, 2.0, 3.0, 4.0)  # m/s^2 on the 100 m circle
SSC_VEHICLE = ch.Vehicle(2.6, 16.0, 100.0, "curvature")


class CircularRun:
    """The synthetic constant-radius run (``synthetic_steady_state_circular``: raised-cosine speed
    changes, steering at each speed's steady angle, the linear single-track vehicle integrated
    (RK4) at 100 Hz, its time histories a cubic spline through that, evaluated at 1 kHz: a smooth
    function of time, so the same run on every grid), with band-limited noise of the synthetic
    runs' levels."""

    def __init__(self, seed: int, delay: float = 0.0, hold: float = 6.0, change: float = 3.0,
                 straight: float = 3.0):
        rng = np.random.default_rng([4138, 9, seed])
        v_levels = ssc.speeds_for(SSC_LEVELS, 100.0)
        duration = straight + 1.0 + len(v_levels) * (hold + change) + delay
        ts = grid(100, duration)
        tp = ts - delay
        v = ssc.smooth_steps(tp, v_levels, straight + 1.0, hold, change)
        steer_in = 0.5 - 0.5 * np.cos(np.pi * np.clip((tp - straight) / 1.0, 0.0, 1.0))
        swa = np.array([ssc.steady_swa(x, 100.0) for x in v]) * steer_in
        cols = ssc.record(ts, swa, v)
        self.t = grid(FINE, duration)
        self.cols = {k: CubicSpline(ts, cols[k])(self.t) for k in ssc.NOISE}
        self.noise = {k: band_noise(rng, s, 12.0) for k, s in ssc.NOISE.items()}
        self.delay = delay

    def sample(self, fs: int, offset: float = 0.0) -> Run:
        k = FINE // fs
        t = self.t[::k]
        c = {name: np.asarray(self.cols[name])[::k] + self.noise[name](t - self.delay) for name in ssc.NOISE}
        sig = {"steering_wheel_angle": np.radians(c["SWA"]), "yaw_rate": np.radians(c["YawRate"]),
               "lateral_acceleration": c["Ay"], "speed": c["vx"] / 3.6, "side_slip_angle": np.radians(c["Beta"])}
        return Run(name="run01", path=Path("run01.csv"), t=t + offset, signals=sig)


def circular_result(run: Run, analysis: dict = SSC_ANALYSIS) -> tuple[ch.Points, float, float]:
    a = {**analysis, "sample_time": float(run.t[1] - run.t[0])}
    pts = sscp.run_points(sscp.prepare_run(run, a), None, True)["experiment"]
    return (pts, ch.understeer_gradient(pts, SSC_VEHICLE, (0.4, 4.5)),
            ch.gain_at_speed(pts, pts.r, 15.0))


@SETTINGS
@given(seed=st.integers(0, 2**16), delay=DELAYS, offset=OFFSETS)
def test_steady_state_circular_points_are_the_same_at_every_rate_and_shift(seed, delay, offset):
    """The quasi-steady points (one per hold), their spans and means, the understeer gradient and
    the yaw-rate gain of one run agree on every grid, with shifted time stamps and delayed."""
    base = CircularRun(seed)
    ref_pts, ref_u, ref_g = circular_result(base.sample(FINE))
    assert len(ref_pts) == len(SSC_LEVELS)
    delayed = CircularRun(seed, delay)
    for fs in RATES:
        dt = 1.0 / fs
        for run, shift in ((base, offset), (delayed, delay + offset)):
            pts, u, g = circular_result(run.sample(fs, offset))
            where = (fs, shift)
            assert len(pts) == len(ref_pts), where
            # a point's span: its first sample and the end of its last sample's period
            spans = np.array(pts.spans) + (0.0, dt) - shift
            ref_spans = np.array(ref_pts.spans) + (0.0, 1.0 / FINE)
            if run is base:  # the same test intervals on the signal: the same span to a sample
                np.testing.assert_allclose(spans, ref_spans, atol=dt + 1.0 / FINE, rtol=0, err_msg=str(where))
            else:  # test intervals moved against the signal: the same hold (module doc)
                overlap = np.minimum(spans[:, 1], ref_spans[:, 1]) - np.maximum(spans[:, 0], ref_spans[:, 0])
                assert np.all(overlap > 0.5 * SSC_ANALYSIS["point_duration"]), (where, spans, ref_spans)
            # means over 2 s of a steady signal: the noise's share that differs between the spans
            np.testing.assert_allclose(pts.ay, ref_pts.ay, atol=0.5 * ssc.NOISE["Ay"], rtol=0, err_msg=str(where))
            np.testing.assert_allclose(pts.v, ref_pts.v, atol=0.5 * ssc.NOISE["vx"] / 3.6, rtol=0,
                                       err_msg=str(where))
            assert near(u / ref_u, 1.0, 2e-3) and near(g / ref_g, 1.0, 1e-3), (where, u, ref_u, g, ref_g)


def test_the_bundled_circular_runs_give_the_same_points_at_every_rate():
    """The bundled 25 Hz runs on every grid from 50 Hz to 1 kHz: 17 points per run, the same
    understeer gradient. With the seed's literal count of independent values the 1 kHz grid lost
    up to 7 of the 17 holds (kept here as the cause)."""
    m = _bundled("SSC-R100")
    a = dict(m.analysis)
    veh = sscp.vehicle(a)
    ref = {}
    for fs in (25, *RATES):
        dt = 1.0 / fs
        for r in load_runs(m, dt):
            p = sscp.prepare_run(r, {**a, "sample_time": dt})
            pts = sscp.run_points(p, None, True)["experiment"]
            assert len(pts) == 17, (fs, r.name)
            u = ch.understeer_gradient(pts, veh, (0.4, 3.1))
            ref.setdefault(r.name, u)
            # the means of the last 2 s of each hold move by a sample's share of the noise
            assert near(u / ref[r.name], 1.0, 0.02), (fs, r.name, u, ref[r.name])
    run = load_runs(m, 1.0 / FINE)[1]
    zeroed, _ = sscp.zeroed(run, tuple(a["zero_window"]))
    literal, _ = ch.quasi_steady_mask(zeroed.t, zeroed.signals, "discrete", 2.0, 0.1, 0.95,
                                      hold_speed_rate=a["quasi_steady"]["hold_speed_rate"],
                                      tested=ch.HOLD_TESTED, independent=None)
    kept, _ = ch.quasi_steady_mask(zeroed.t, zeroed.signals, "discrete", 2.0, 0.1, 0.95,
                                   hold_speed_rate=a["quasi_steady"]["hold_speed_rate"],
                                   tested=ch.HOLD_TESTED)
    assert literal.mean() < 0.8 * kept.mean()


# --------------------------------------------------------------------------------------------
# FMVSS 126 sine with dwell (S7.11)

SWD_TIMES = {"times": {"ratio_1s": 1.0, "ratio_175s": 1.75, "displacement": 1.07}}
SWD_OUTPUTS = ("yaw_rate", "lateral_acceleration")
SWD_NOISE = {"steering_wheel_angle": math.radians(0.05), "yaw_rate": math.radians(0.1),
             "lateral_acceleration": 0.04}  # the synthetic runs' (synthetic_sine_with_dwell.NOISE)


class DwellRun:
    """The S7.9.1 steering after a straight lead-in, the ``vdspec init`` vehicle simulated at
    1 kHz (``synthetic_sine_with_dwell.simulate``), band-limited noise and sensor offsets."""

    def __init__(self, seed: int, scalar: float, delay: float = 0.0, duration: float = 7.0):
        rng = np.random.default_rng([126, 9, seed])
        start = rng.uniform(1.3, 1.6) + delay
        self.amplitude = scalar * sswd.steady_A() * rng.uniform(0.995, 1.005)
        t = grid(FINE, duration + delay)
        swa = swd_profile(t - start, self.amplitude)
        self.vx = np.full(t.size, sswd.SPEED + rng.uniform(-0.2, 0.2))
        out = sswd.simulate(t, swa, self.vx, SWD_VEHICLE)
        self.t, self.clean = t, {"steering_wheel_angle": swa, "yaw_rate": out["r"],
                                 "lateral_acceleration": out["ay"]}
        self.noise = {k: (band_noise(rng, s), rng.normal(0.0, s)) for k, s in SWD_NOISE.items()}
        self.delay = delay

    def sample(self, fs: int, offset: float = 0.0) -> Run:
        k = FINE // fs
        t = self.t[::k]
        sig = {s: y[::k] + self.noise[s][0](t - self.delay) + self.noise[s][1] for s, y in self.clean.items()}
        sig["speed"] = self.vx[::k]
        return Run(name="run", path=Path("run.csv"), t=t + offset, signals=sig)


def dwell_result(run: Run, processing: Processing | None = None, analysis: dict | None = None) -> dict:
    prep = swdp.prepare(run, processing or Processing(), analysis or SWD_TIMES, SWD_OUTPUTS)
    ev, t = prep.events, run.t
    r, ay = prep.experiment["yaw_rate"], prep.experiment["lateral_acceleration"]
    return {"bos": ev.bos, "reversal": ev.reversal, "cos": ev.cos, "zeroing": prep.zeroing.end,
            "peak_time": swdm.second_peak(t, r, ev)[0], "amplitude": ev.amplitude,
            "peak": swdm.peak_yaw_rate(t, r, ev), "ratio_1s": swdm.yaw_rate_ratio(t, r, ev, 1.0),
            "ratio_175s": swdm.yaw_rate_ratio(t, r, ev, 1.75),
            "displacement": swdm.lateral_displacement(t, ay, ev, 1.07)}


def assert_dwell_agrees(got: dict, ref: dict, dt: float, shift: float, where: str) -> None:
    for k in ("bos", "reversal", "cos", "peak_time"):
        assert near(got[k] - shift, ref[k], dt), (where, k, got[k] - shift, ref[k])
    # the zeroing range ends at the first sample above 75 deg/s: a sample of each grid
    assert near(got["zeroing"] - shift, ref["zeroing"], dt + 1.0 / FINE), (where, got["zeroing"], ref["zeroing"])
    # the dwell level and the peak are samples: |y''| dt^2 / 8 of a 0.7 Hz sine, plus the noise
    w = 2.0 * np.pi * 0.7
    assert near(got["amplitude"], ref["amplitude"],
                ref["amplitude"] * (w * dt) ** 2 / 8 + 0.5 * SWD_NOISE["steering_wheel_angle"]), where
    assert near(got["peak"], ref["peak"], ref["peak"] * (w * dt) ** 2 / 8 + 0.5 * SWD_NOISE["yaw_rate"]), where
    for k in ("ratio_1s", "ratio_175s"):  # shares of the peak: the yaw rate's error over the peak
        assert near(got[k], ref[k], ((w * dt) ** 2 / 8 + SWD_NOISE["yaw_rate"] / ref["peak"])), (where, k)
    # twice integrated from BOS (trapezoid, O(dt^2)); BOS within a fraction of a sample
    assert near(got["displacement"] / ref["displacement"], 1.0, 5e-3), (where, got["displacement"])


@SETTINGS
@given(seed=st.integers(0, 2**16), scalar=st.sampled_from([1.5, 2.0, 3.0]), delay=DELAYS,
       offset=OFFSETS)
def test_sine_with_dwell_events_and_metrics_are_the_same_at_every_rate_and_shift(seed, scalar, delay, offset):
    """BOS, the reversal, COS, the zeroing range, the second yaw-rate peak, the yaw-rate ratios
    and the lateral displacement of one run agree on every grid, delayed and with shifted time
    stamps."""
    ref = dwell_result(DwellRun(seed, scalar).sample(FINE))
    run = DwellRun(seed, scalar, delay)
    for fs in RATES:
        assert_dwell_agrees(dwell_result(run.sample(fs, offset)), ref, 1.0 / fs, delay + offset, f"{fs} Hz")


def test_the_bundled_sine_with_dwell_runs_agree_at_every_rate():
    m = _bundled("SWD-80")
    a = dict(m.analysis)
    p = Processing.of(a)
    bases = load_runs(m, 0.01)
    refs = [dwell_result(_lowpassed(b, FINE), p, a) for b in bases]
    for fs in RATES:
        for base, ref in zip(bases, refs, strict=True):
            got = dwell_result(_lowpassed(base, fs), p, a)  # accepted on every grid
            assert_dwell_agrees(got, ref, 1.0 / fs, 0.0, f"{base.name} {fs} Hz")
