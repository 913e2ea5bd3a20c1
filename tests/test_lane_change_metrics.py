"""Double lane change metrics (vdspec/maneuvers/lane_change/metrics.py; seed 4.5.1, eq. 4.10).

Truth: input ``u = A + wave1 + wave2`` (one sine period per lane change, see
test_lane_change_signals) and output ``y = y0 + g1 wave1(t - d1) + g2 wave2(t - d2)``: each
half is a pure gain and delay, so lag_k = d_k, the output's extrema are the input's moved by
d_k and scaled by g_k, and the peak ratios are g_k. With a 1.5 s middle the output of one half
does not reach into the other half's shifted window for lags up to 0.5 s, so each half sees a
pure delay.

Tolerances: the lag comes from a parabola through the correlation at three integer lags; for a
correlation peak of width ~1/f this is off by O(dt**2 f): below dt / 300 for 0.5-1 Hz waves
at dt = 0.005-0.01 s; dt / 50 is allowed (dt / 20 for the noise-free sign checks). Extremum
times and values: as in test_lane_change_signals (fit bias).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vdspec.errors import AnalysisError
from vdspec.maneuvers.lane_change.metrics import (
    cross_correlation_lag,
    four_extrema,
    half_extrema,
    half_lags,
    lane_change_metrics,
    peak_ratio,
    peak_ratios,
    portion_extrema,
    ratio,
)
from vdspec.maneuvers.lane_change.signals import lane_change_points, portions, reference_points

SETTINGS = settings(max_examples=25, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


def wave(t, t0, f, a):
    """One sine period ``a sin(2 pi f (t - t0))`` on [t0, t0 + 1/f], zero elsewhere."""
    x = t - t0
    return np.where((x >= 0) & (x <= 1 / f), a * np.sin(2 * np.pi * f * x), 0.0)


class Run:
    """Input and output of a constructed double lane change with known lags and gains."""

    def __init__(self, dt=0.01, t1=2.0, f1=0.7, a1=1.2, gap=1.5, f2=0.75, a2=1.0, A=0.0,
                 d1=0.12, d2=0.2, g1=0.3, g2=0.36, y0=0.0, tail=3.0):
        self.dt, self.f1, self.f2, self.A, self.y0 = dt, f1, f2, A, y0
        self.d1, self.d2, self.g1, self.g2 = d1, d2, g1, g2
        t2 = t1 + 1 / f1 + gap
        self.t = np.round(np.arange(0.0, t2 + 1 / f2 + tail, dt), 10)
        t = self.t
        self.u = A + wave(t, t1, f1, a1) + wave(t, t2, f2, -a2)
        self.y = y0 + g1 * wave(t, t1 + d1, f1, a1) + g2 * wave(t, t2 + d2, f2, -a2)
        self.in_t = np.array([t1 + 0.25 / f1, t1 + 0.75 / f1, t2 + 0.25 / f2, t2 + 0.75 / f2])
        self.out_t = self.in_t + np.array([d1, d1, d2, d2])
        self.out_v = y0 + np.array([g1 * a1, -g1 * a1, -g2 * a2, g2 * a2])
        self.points = lane_change_points(t, self.u)
        self.split = self.points.split

    def tol_value(self, h=0.1):
        w = 2 * np.pi * max(self.f1, self.f2)
        return np.max(np.abs(self.out_v - self.y0)) * (w * h) ** 4 / 150


@SETTINGS
@given(d1=st.floats(0.0, 0.4), d2=st.floats(0.0, 0.4), f1=st.floats(0.5, 1.0),
       f2=st.floats(0.5, 1.0), dt=st.sampled_from([0.01, 0.005]))
def test_half_lags_of_pure_delays(d1, d2, f1, f2, dt):
    run = Run(dt=dt, d1=d1, d2=d2, f1=f1, f2=f2)
    lag1, lag2 = half_lags(run.t, run.u, run.y, run.split)
    assert lag1 == pytest.approx(d1, abs=dt / 50)
    assert lag2 == pytest.approx(d2, abs=dt / 50)


@pytest.mark.parametrize("d", [0.0, 0.0437, 0.25])
def test_overall_lag_equals_a_common_delay(d):
    run = Run(d1=d, d2=d, A=0.03, y0=-0.01)
    lag = cross_correlation_lag(run.t, run.u, run.y, u0=run.A, y0=run.y0)
    assert lag == pytest.approx(d, abs=run.dt / 20)


def test_sign_convention_output_leading_is_negative():
    run = Run(d1=-0.08, d2=-0.15)
    lag1, lag2 = half_lags(run.t, run.u, run.y, run.split)
    assert lag1 == pytest.approx(-0.08, abs=1e-3) and lag2 == pytest.approx(-0.15, abs=1e-3)
    # swapping input and output flips the sign
    assert cross_correlation_lag(run.t, run.y, run.u) == pytest.approx(
        -cross_correlation_lag(run.t, run.u, run.y), abs=1e-3)


def test_lag_is_nan_where_undefined():
    run = Run(d1=0.1, d2=0.1)
    assert math.isnan(cross_correlation_lag(run.t, run.u, -run.y))  # anti-correlated output
    assert math.isnan(cross_correlation_lag(run.t, run.u, run.y, max_lag=0.05))  # beyond range
    assert math.isnan(cross_correlation_lag(run.t, run.u, np.zeros(run.t.size)))  # no output
    assert math.isnan(cross_correlation_lag(run.t, np.zeros(run.t.size), run.y))  # no input


def test_second_portion_delay_moves_only_the_second_half():
    base, later = Run(d2=0.2), Run(d2=0.27)
    mb = lane_change_metrics(base.t, base.u, base.y, base.split)
    ml = lane_change_metrics(later.t, later.u, later.y, later.split)
    assert later.split == base.split
    for key in ("lag_1", "extremum_time_1", "extremum_time_2", "extremum_value_1",
                "extremum_value_2", "peak_ratio_1"):
        assert ml[key] == mb[key], key
    assert ml["lag_2"] - mb["lag_2"] == pytest.approx(0.07, abs=base.dt / 20)
    for key in ("extremum_time_3", "extremum_time_4"):
        assert ml[key] - mb[key] == pytest.approx(0.07, abs=base.dt / 50)
    assert ml["extremum_value_3"] == pytest.approx(mb["extremum_value_3"], abs=1e-4)
    assert ml["peak_ratio_2"] == pytest.approx(mb["peak_ratio_2"], abs=1e-4)


def test_later_second_lane_change_moves_only_the_second_half():
    """A longer middle portion moves the second wave of input and output by 0.4 s: relative
    to the second reference point nothing changes, and the first half not at all."""
    base, later = Run(gap=1.5), Run(gap=1.9)
    out = []
    for run in (base, later):
        refs = reference_points(run.t, run.u, run.points, "a")
        out.append(lane_change_metrics(run.t, run.u, run.y, run.split, refs=refs))
    mb, ml = out
    assert later.split - base.split == pytest.approx(0.2, abs=1e-6)
    for key in mb:
        if key == "lag":
            continue  # the overall lag mixes both halves
        assert ml[key] == pytest.approx(mb[key], abs=1e-6), key


@pytest.mark.parametrize("y0, A", [(0.0, 0.0), (0.02, -0.05)])
def test_extrema_and_peak_ratios(y0, A):
    run = Run(y0=y0, A=A, d1=0.13, d2=0.21, g1=0.3, g2=0.39)
    times, values = four_extrema(run.t, run.y, run.split)
    np.testing.assert_allclose(times, run.out_t, atol=run.dt / 50, rtol=0)
    np.testing.assert_allclose(values, run.out_v, atol=run.tol_value(), rtol=0)
    refs = reference_points(run.t, run.u, run.points, "b")
    rel, _ = four_extrema(run.t, run.y, run.split, refs=refs)
    np.testing.assert_allclose(rel, run.out_t - np.repeat(refs, 2), atol=run.dt / 50, rtol=0)
    assert rel[0] < 0 < rel[1] and rel[2] < 0 < rel[3]  # method (b): either side of the refs
    p1, p2, pr = peak_ratios(run.t, run.u, run.y, run.split, u0=A, y0=y0)
    assert p1 == pytest.approx(0.3, rel=1e-3) and p2 == pytest.approx(0.39, rel=1e-3)
    assert pr == pytest.approx(0.39 / 0.3, rel=2e-3)
    m = lane_change_metrics(run.t, run.u, run.y, run.split, u0=A, y0=y0)
    assert m["lag_ratio"] == pytest.approx(0.21 / 0.13, rel=1e-3)
    assert m["peak_ratio_ratio"] == pytest.approx(pr, rel=1e-12)
    assert sorted(m) == sorted(
        ["lag", "lag_1", "lag_2", "lag_ratio", "peak_ratio_1", "peak_ratio_2",
         "peak_ratio_ratio"] + [f"extremum_{w}_{i}" for w in ("time", "value")
                                for i in range(1, 5)])


def test_input_extrema_are_the_steering_points():
    run = Run()
    times, values = four_extrema(run.t, run.u, run.split)
    np.testing.assert_allclose(times, run.points.extrema_t, atol=1e-12, rtol=0)
    np.testing.assert_allclose(values, run.points.extrema_value, atol=1e-12, rtol=0)


def test_noisy_measurement():
    """SNR 50 on input and output: lags within 5 ms, extremum times within 20 ms."""
    run = Run(d1=0.11, d2=0.19)
    rng = np.random.default_rng(5)
    u = run.u + rng.normal(0.0, 0.02, run.t.size)
    y = run.y + rng.normal(0.0, 0.36 / 50, run.t.size)
    p = lane_change_points(run.t, u)
    lag1, lag2 = half_lags(run.t, u, y, p.split)
    assert lag1 == pytest.approx(0.11, abs=0.005) and lag2 == pytest.approx(0.19, abs=0.005)
    times, _ = four_extrema(run.t, y, p.split)
    np.testing.assert_allclose(times, run.out_t, atol=0.02, rtol=0)
    p1, p2, _ = peak_ratios(run.t, u, y, p.split)
    assert p1 == pytest.approx(0.3, rel=0.03) and p2 == pytest.approx(0.36, rel=0.03)


def test_metrics_share_the_extrema_of_each_half():
    """Each half's extrema are found once (issue 9) and give the four extrema and the peak ratio
    alike: `lane_change_metrics` equals its parts, also with the input's `half_extrema` handed in
    (the pipeline finds them once per run for every output)."""
    run = Run(d1=0.11, d2=0.19)
    rng = np.random.default_rng(8)
    u = run.u + rng.normal(0.0, 0.02, run.t.size)
    y = run.y + rng.normal(0.0, 0.36 / 50, run.t.size)
    p = lane_change_points(run.t, u)
    refs = reference_points(run.t, u, p)
    kw = {"u0": 0.01, "y0": -0.02, "u_noise": 0.02, "y_noise": 0.007}
    u_halves = half_extrema(run.t, u, p.split, 0.02)
    halves = [portion_extrema(run.t[s], u[s], noise_floor=0.02) for s in portions(run.t, p.split)]
    assert list(u_halves) == halves
    got = lane_change_metrics(run.t, u, y, p.split, refs, **kw)
    assert lane_change_metrics(run.t, u, y, p.split, refs, u_halves=u_halves, **kw) == got
    times, values = four_extrema(run.t, y, p.split, refs, noise_floor=0.007)
    assert [got[f"extremum_time_{k}"] for k in range(1, 5)] == list(times)
    assert [got[f"extremum_value_{k}"] for k in range(1, 5)] == list(values)
    ratios = peak_ratios(run.t, u, y, p.split, **kw)
    assert (got["peak_ratio_1"], got["peak_ratio_2"], got["peak_ratio_ratio"]) == ratios
    s1, _ = portions(run.t, p.split)
    assert peak_ratio(run.t[s1], u[s1], y[s1], **kw) == ratios[0]
    assert (got["lag_1"], got["lag_2"]) == half_lags(run.t, u, y, p.split, 0.5, kw["u0"], kw["y0"])


def test_missing_extremum_is_nan():
    t = np.arange(0.0, 3.0, 0.01)
    y = np.sin(np.pi * t / 3.0)  # one maximum, no minimum inside
    (t1, v1), (t2, v2) = portion_extrema(t, y)
    assert t1 == pytest.approx(1.5, abs=1e-3) and v1 == pytest.approx(1.0, abs=1e-3)
    assert math.isnan(t2) and math.isnan(v2)
    assert math.isnan(peak_ratio(t, np.zeros(t.size), y))  # the input does not move


def test_ratio():
    assert ratio(1.0, 2.0) == 0.5
    assert math.isnan(ratio(1.0, 0.0)) and math.isnan(ratio(math.nan, 1.0))


def test_input_errors():
    run = Run()
    with pytest.raises(AnalysisError) as exc:
        cross_correlation_lag(run.t, run.u, run.y[:-1])
    assert "same length" in exc.value.message
    with pytest.raises(AnalysisError) as exc:
        cross_correlation_lag(run.t, run.u, run.y, max_lag=0.01)
    assert "the lag search needs at least 2" in exc.value.message
    with pytest.raises(AnalysisError) as exc:
        cross_correlation_lag(run.t, run.u, run.y, window=(100.0, 101.0))
    assert "holds 0 samples" in exc.value.message
    with pytest.raises(AnalysisError) as exc:
        peak_ratios(run.t, run.u, run.y, run.split, u0=math.nan)
    assert "u0 must be a finite level" in exc.value.message
    with pytest.raises(AnalysisError) as exc:
        half_lags(run.t, run.u, run.y, run.t[-1] + 1.0)
    assert "fewer than 2 samples in a portion" in exc.value.message
