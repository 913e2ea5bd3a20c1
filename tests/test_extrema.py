"""Extremum detection robust to sensor noise (vdspec/signals/extrema.py; seed 4.5.1).

Truth: sine waves with known extrema. Tolerances:

* noise-free, fit over +-h (h = fit_width / 2): the least-squares parabola on a cosine peak
  is off in value by about (w h)**4 / 280 of the amplitude and, for a window not centred on
  the peak, in time by a small fraction of dt; the tests allow (w h)**4 / 150 and dt / 50;
* the 3-sample parabola (fit_width=0): time error <= dt**2 w / 6, value error <= (w dt)**3 / 16
  of the amplitude, to leading order;
* noise of std sigma: the time of a fitted vertex scatters by sigma / (2 c sqrt(sum x**2))
  (c = a w**2 / 2), about 0.004 s at sigma = a / 50 and 0.7 Hz; allowed: 0.03 s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vdspec.errors import AnalysisError
from vdspec.signals.extrema import estimate_noise, extrema_of, find_extrema

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


def wave(t, t0, f, a):
    """One sine period ``a sin(2 pi f (t - t0))`` on [t0, t0 + 1/f], zero elsewhere."""
    x = t - t0
    return np.where((x >= 0) & (x <= 1 / f), a * np.sin(2 * np.pi * f * x), 0.0)


def lane_change(dt=0.01, f1=0.7, f2=0.75, a1=1.2, a2=1.0, gap=1.5, t1=2.0):
    """Double lane change steering: entry, wave 1, steady middle, wave 2 (B, C same sign), exit.
    Returns t, u and the five extremum times (E1, B, plateau, C, E4) where known (plateau NaN)."""
    t2 = t1 + 1 / f1 + gap
    t = np.round(np.arange(0.0, t2 + 1 / f2 + 3.0, dt), 10)
    u = wave(t, t1, f1, a1) + wave(t, t2, f2, -a2)
    times = [t1 + 0.25 / f1, t1 + 0.75 / f1, math.nan, t2 + 0.25 / f2, t2 + 0.75 / f2]
    return t, u, np.array(times)


@pytest.mark.parametrize("dt", [0.01, 0.005, 0.02])
@pytest.mark.parametrize("fit_width", [0.2, 0.0])
def test_sine_extrema_times_and_values(dt, fit_width):
    f, a = 0.7, 1.3
    t = np.round(np.arange(0.0, 6.0, dt), 10)
    u = a * np.sin(2 * np.pi * f * (t - 0.3))
    ext = find_extrema(t, u, fit_width=fit_width)
    truth_t = 0.3 + 0.25 / f + np.arange(8) * 0.5 / f
    assert ext.t.size == truth_t.size == 8
    w = 2 * np.pi * f
    if fit_width:
        h = round(fit_width / (2 * dt)) * dt
        tol_t, tol_v = dt / 50, a * (w * h) ** 4 / 150
    else:
        tol_t, tol_v = dt**2 * w / 6 * 1.1, a * (w * dt) ** 3 / 16 * 1.1
    np.testing.assert_allclose(ext.t, truth_t, atol=tol_t, rtol=0)
    np.testing.assert_allclose(ext.value, a * (-1.0) ** np.arange(8), atol=tol_v, rtol=0)
    assert list(ext.kind) == [1, -1] * 4
    assert ext.noise <= a * (w * dt) ** 3  # the third differences of a smooth signal


def test_estimate_noise_recovers_white_noise():
    t = np.arange(0.0, 20.0, 0.01)
    clean = 1.5 * np.sin(2 * np.pi * 0.7 * t)
    for sigma in (0.001, 0.01, 0.05):
        y = clean + np.random.default_rng(1).normal(0.0, sigma, t.size)
        assert estimate_noise(y) == pytest.approx(sigma, rel=0.06)
    assert estimate_noise([1.0, 2.0, 3.0]) == 0.0


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), snr=st.floats(50.0, 2000.0),
       dt=st.sampled_from([0.01, 0.005]))
def test_noise_creates_no_extra_extrema(seed, snr, dt):
    """Up to a noise std of 1/50 of the wave amplitude (SNR >= 50): the same extrema as the
    noise-free signal, in kind and order, at nearly the same times; the entry, the steady middle
    and the exit stay free of extrema."""
    t, u, times = lane_change(dt=dt, a1=1.0, a2=1.0)
    sigma = 1.0 / snr
    noisy = u + np.random.default_rng(seed).normal(0.0, sigma, t.size)
    clean, ext = find_extrema(t, u), find_extrema(t, noisy)
    assert list(ext.kind) == list(clean.kind) == [1, -1, 1, -1, 1]
    wave_ext = [0, 1, 3, 4]  # the plateau's maximum lies anywhere on the plateau
    np.testing.assert_allclose(ext.t[wave_ext], times[wave_ext], atol=0.03, rtol=0)
    np.testing.assert_allclose(ext.value[wave_ext], clean.value[wave_ext], atol=3 * sigma,
                               rtol=0)
    # on the plateau between the waves, which starts at t1 + 1 / f1 = 2 + 1 / 0.7 = 3.4286 s (the
    # bound was 3.43, which the plateau sample at 3.43 s itself fails: seed 69263, SNR 50, dt 0.01)
    assert 2.0 + 1 / 0.7 < ext.t[2] < 5.0


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), sigma=st.floats(1e-4, 0.05))
def test_pure_noise_has_no_extrema(seed, sigma):
    t = np.arange(0.0, 10.0, 0.01)
    y = 0.3 + np.random.default_rng(seed).normal(0.0, sigma, t.size)
    assert len(find_extrema(t, y)) == 0


def test_low_pass_noise_needs_the_noise_level_given():
    """Filtered noise fools the third-difference estimate; given its std, nothing is found."""
    from scipy import signal

    t = np.arange(0.0, 10.0, 0.01)
    b, a = signal.butter(2, 5.0 / 50.0)
    y = signal.filtfilt(b, a, np.random.default_rng(4).normal(0.0, 0.05, t.size))
    assert estimate_noise(y) < 0.2 * y.std()
    assert len(find_extrema(t, y, noise=float(y.std()))) == 0


def test_constant_and_edge_extrema():
    t = np.arange(0.0, 2.0, 0.01)
    assert len(find_extrema(t, np.full(t.size, 2.0))) == 0
    ramp = find_extrema(t, t.copy())  # the maximum is the last sample: not observed
    assert len(ramp) == 0
    # a maximum at 2/3 s, and the record ends while the signal still falls
    half = find_extrema(t, np.sin(0.75 * np.pi * t))
    assert list(half.kind) == [1]
    assert half.t[0] == pytest.approx(2 / 3, abs=1e-4)


def test_min_separation_and_alternation():
    t = np.arange(0.0, 3.0, 0.01)
    # two maxima 0.08 s apart with a dip of 0.3 between them, then a clear minimum
    y = (np.exp(-((t - 1.0) / 0.03) ** 2) + 0.95 * np.exp(-((t - 1.08) / 0.03) ** 2)
         - np.exp(-((t - 2.0) / 0.2) ** 2))
    both = find_extrema(t, y, min_separation=0.0, noise=0.0)
    assert list(both.kind) == [1, -1, 1, -1]
    one = find_extrema(t, y, min_separation=0.1, noise=0.0)
    assert list(one.kind) == [1, -1]  # the lower maximum goes, and with it the dip
    assert one.t[0] == pytest.approx(1.0, abs=0.01)


def test_floor_ignores_numerical_ripple():
    t = np.arange(0.0, 4.0, 0.01)
    y = np.sin(2 * np.pi * 0.5 * t) + 1e-4 * np.sin(2 * np.pi * 20 * t)
    assert list(find_extrema(t, y, noise=0.0).kind) == [1, -1, 1, -1]


@pytest.mark.parametrize("kw, text", [
    ({"prominence": 0}, "prominence must be a positive number"),
    ({"noise": -1.0}, "noise must be a finite standard deviation"),
    ({"floor": 1.0}, "floor must be a fraction"),
    ({"min_separation": -0.1}, "min_separation must be a duration"),
    ({"fit_width": math.inf}, "fit_width must be a duration"),
])
def test_bad_options(kw, text):
    t = np.arange(0.0, 1.0, 0.01)
    with pytest.raises(AnalysisError) as exc:
        find_extrema(t, np.sin(t), **kw)
    assert text in exc.value.message and exc.value.hint


def test_nonuniform_time_is_an_error():
    t = np.array([0.0, 0.01, 0.03, 0.04])
    with pytest.raises(AnalysisError) as exc:
        find_extrema(t, np.zeros(4))
    assert "uniformly sampled" in exc.value.message


def _polyfit_vertex(t, y, c, kind, h):
    """The refinement's parabola by `np.polyfit` (the implementation before issue 9): offset,
    time and value of the vertex; offset inf if it opens the wrong way."""
    x = (t[c - h:c + h + 1] - t[c]) / (t[c + 1] - t[c])
    c2, c1, c0 = np.polyfit(x, y[c - h:c + h + 1], 2)
    if not c2 * kind < 0:
        return math.inf, math.nan, math.nan
    xv = -c1 / (2.0 * c2)
    return xv, float(t[c] + xv * (t[c + 1] - t[c])), float(c0 - c1 * c1 / (4.0 * c2))


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), h=st.integers(1, 25), dt=st.sampled_from([0.001, 0.005, 0.01, 0.02]),
       t0=st.sampled_from([0.0, 3.7, 512.3]), scale=st.floats(1e-6, 1e3))
def test_closed_form_parabola_is_polyfit(seed, h, dt, t0, scale):
    """The closed-form fit (normal equations in an orthogonal basis) gives the vertex of
    `np.polyfit`'s parabola to rounding (issue 9): the time within 1e-9 of a sample interval,
    the value within 1e-12 of the window's range, on noisy parabolas of any curvature, offset
    and vertex position. (On the example, DLC-60, every number of the results stays within
    1.4e-11 relative of the polyfit version.)"""
    from vdspec.signals.extrema import _fit

    rng = np.random.default_rng(seed)
    n = 2 * h + 5
    t = np.round(t0 + np.arange(n) * dt, 10)
    c = h + 1
    a = scale * rng.uniform(0.1, 5.0) * rng.choice([-1.0, 1.0])
    y = (-a * ((np.arange(n) - c) - rng.uniform(-h, h)) ** 2 + scale * rng.uniform(-10, 10)
         + rng.normal(0.0, abs(a) * rng.uniform(0.0, 3.0), n))
    kind = 1 if a > 0 else -1
    ref, got = _polyfit_vertex(t, y, c, kind, h), _fit(t, y, c, kind, h)
    if math.isinf(ref[0]) or math.isinf(got[0]):
        assert math.isinf(ref[0]) and math.isinf(got[0])
        return
    assert abs(got[1] - ref[1]) <= 1e-9 * dt
    assert abs(got[2] - ref[2]) <= 1e-12 * np.ptp(y[c - h:c + h + 1])


def test_extrema_of_is_find_extrema_of_a_checked_record():
    t, u, _ = lane_change()
    u = u + np.random.default_rng(3).normal(0.0, 0.01, t.size)
    a, b = find_extrema(t, u), extrema_of(t, u)
    for name in ("t", "value", "kind", "index", "prominence"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert (a.threshold, a.noise) == (b.threshold, b.noise)


def test_estimate_noise_median_is_numpy_median():
    from vdspec.signals.extrema import _median

    rng = np.random.default_rng(5)
    for size in (1, 2, 3, 4, 57, 200):
        y = np.round(rng.normal(size=size), 2)  # ties as well
        assert _median(y) == float(np.median(y))
