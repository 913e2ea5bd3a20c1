"""ISO 7401 frequency-response characteristic values (vdspec.metrics.frequency) against
analytic transfer functions, and the validity limit.

Tolerances follow from the grid step df, not from trial and error:

* a crossing is linearly interpolated between two bins; the interpolant differs from the curve
  by at most df^2/8 max|g''| on that segment, so the crossing frequency is off by at most that
  over min|g'| (mean value theorem), the phase at a frequency by df^2/8 max|phi''|;
* the peak is the vertex of the parabola through three bins: frequency error about
  df^2 |g'''| / (6 |g''|), value error df^3 |g'''| / 16 (leading order, as for the step
  metrics); the next order is allowed for by a factor 2.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import brentq

from vdspec.errors import AnalysisError
from vdspec.metrics.frequency import (
    FREQUENCY_METRICS,
    bandwidth_3db,
    equivalent_time_lag,
    frequency_at_phase,
    peak_frequency,
    peak_to_steady_ratio,
    phase_at,
    steady_state_gain,
    validity_limit,
)
from vdspec.signals.spectral import (
    cut_run,
    effective_span,
    gain_phase_intervals,
    transfer_functions,
)

sys.path.insert(0, str(Path(__file__).parent))
from test_spectral import (  # noqa: E402
    SETTINGS,
    closed_form,
    sampled_truth,
    simulate,
    sweep_input,
)


class SecondOrder:
    """H(f) = K wn^2 / (s^2 + 2 zeta wn s + wn^2), s = j 2 pi f."""

    def __init__(self, K=0.3, fn=1.2, zeta=0.3):
        self.K, self.fn, self.zeta = K, fn, zeta

    def H(self, f):
        r = np.asarray(f, float) / self.fn
        return self.K / (1 - r**2 + 2j * self.zeta * r)

    def gain(self, f):
        return np.abs(self.H(f))

    def phase(self, f):
        r = np.asarray(f, float) / self.fn
        return -np.degrees(np.arctan2(2 * self.zeta * r, 1 - r**2))

    @property
    def f_peak(self):
        return self.fn * math.sqrt(1 - 2 * self.zeta**2)

    @property
    def peak_ratio(self):
        return 1 / (2 * self.zeta * math.sqrt(1 - self.zeta**2))

    def f_phase(self, deg):
        """Frequency where the phase is deg (0 > deg > -180): tan(-deg) = 2 zeta r / (1 - r^2)."""
        if deg == -90:
            return self.fn
        c = math.tan(math.radians(-deg))
        # c r^2 + 2 zeta r - c = 0
        return self.fn * (-2 * self.zeta + math.sqrt(4 * self.zeta**2 + 4 * c * c)) / (2 * c)


def derivs(fun, x, h=1e-4):
    d1 = (fun(x + h) - fun(x - h)) / (2 * h)
    d2 = (fun(x + h) - 2 * fun(x) + fun(x - h)) / h**2
    d3 = (fun(x + 2 * h) - 2 * fun(x + h) + 2 * fun(x - h) - fun(x - 2 * h)) / (2 * h**3)
    return d1, d2, d3


def grid(df, f_max=3.0):
    return np.arange(1, int(f_max / df) + 1) * df  # positive bins, as after the usable band


DFS = [1 / 32, 1 / 81.92, 0.002]  # the seed's 32 s, an 8192-point FFT at 100 Hz, fine


# --------------------------------------------------------------------------- peak

@pytest.mark.parametrize("df", DFS)
@pytest.mark.parametrize("zeta", [0.2, 0.35, 0.5])
def test_peak_frequency_and_ratio_of_a_second_order_system(df, zeta):
    s = SecondOrder(zeta=zeta)
    f = grid(df)
    H = s.H(f)
    d1, d2, d3 = derivs(s.gain, s.f_peak)
    fp = peak_frequency(f, H)
    assert abs(fp - s.f_peak) <= 2 * df**2 * abs(d3) / (6 * abs(d2)) + 1e-9
    gss = steady_state_gain(f, H)
    gp = peak_to_steady_ratio(f, H) * gss
    assert abs(gp - s.K * s.peak_ratio) <= 2 * df**3 * abs(d3) / 16 + 1e-9


def test_no_peak_gives_nan():
    f = grid(0.01)
    first_order = 2.0 / (1 + 1j * f / 0.8)
    assert math.isnan(peak_frequency(f, first_order))
    assert math.isnan(peak_to_steady_ratio(f, first_order))
    # a bump of 0.5 % above the steady-state gain is no peak with the default 1 % hysteresis
    bump = SecondOrder(zeta=0.68).H(f)  # Mr = 1.0047
    assert math.isnan(peak_frequency(f, bump))
    assert not math.isnan(peak_frequency(f, bump, hysteresis=0.001))
    # the maximum at the end of the grid: not an observed peak
    assert math.isnan(peak_frequency(f[f < 1.0], SecondOrder(zeta=0.2).H(f[f < 1.0])))


# --------------------------------------------------------------------------- gains, bandwidth

def test_steady_state_gain_is_the_mean_over_the_low_band():
    s = SecondOrder(zeta=0.3)
    f = grid(1 / 32)
    H = s.H(f)
    low = f <= 0.1
    assert steady_state_gain(f, H) == pytest.approx(np.mean(np.abs(H[low])))
    # |H|/K - 1 = (1 - 2 zeta^2) r^2 + O(r^4), r <= 0.1 / fn
    assert steady_state_gain(f, H) == pytest.approx(s.K, rel=1.1 * (0.1 / s.fn) ** 2)
    sel = f >= 0.2  # a sweep from 0.2 Hz: the lowest excited bin
    assert steady_state_gain(f[sel], H[sel]) == pytest.approx(np.abs(H[sel][0]))
    assert steady_state_gain(f, H, band=(0.3, 0.5)) == pytest.approx(
        np.mean(np.abs(H[(f >= 0.3) & (f <= 0.5)])))
    with pytest.raises(AnalysisError, match="steady-state band 0.01-0.02 Hz holds no frequency"):
        steady_state_gain(f, H, band=(0.01, 0.02))


@pytest.mark.parametrize("df", DFS)
@pytest.mark.parametrize("zeta", [0.3, 0.7, 1.0])
def test_bandwidth_3db_of_a_second_order_system(df, zeta):
    s = SecondOrder(zeta=zeta)
    f = grid(df, 6.0)
    H = s.H(f)
    level = 10 ** (-3 / 20) * steady_state_gain(f, H)
    f3 = brentq(lambda x: s.gain(x) - level, s.f_peak if zeta < 0.7 else 1e-3, 6.0)
    fb = bandwidth_3db(f, H)
    xs = np.linspace(f3 - df, f3 + df, 21)
    d1, d2, _ = derivs(s.gain, xs)
    assert abs(fb - f3) <= df**2 / 8 * np.max(np.abs(d2)) / np.min(np.abs(d1)) + 1e-12
    assert math.isnan(bandwidth_3db(f[f < 0.5 * f3], H[f < 0.5 * f3]))  # never falls 3 dB


# --------------------------------------------------------------------------- phase

@pytest.mark.parametrize("df", DFS)
def test_phase_metrics_of_a_second_order_system(df):
    s = SecondOrder(fn=1.2, zeta=0.4)
    f = grid(df)
    H = s.H(f)
    _, d2, _ = derivs(s.phase, np.linspace(1 - df, 1 + df, 11))
    p1 = phase_at(f, H, 1.0)
    assert abs(p1 - s.phase(1.0)) <= df**2 / 8 * np.max(np.abs(d2)) + 1e-12
    assert equivalent_time_lag(f, H) == pytest.approx(-p1 / 360.0)
    for level in (-45.0, -90.0):
        fx = s.f_phase(level)
        xs = np.linspace(fx - df, fx + df, 21)
        d1, d2, _ = derivs(s.phase, xs)
        bound = df**2 / 8 * np.max(np.abs(d2)) / np.min(np.abs(d1)) + 1e-12
        assert abs(frequency_at_phase(f, H, level) - fx) <= bound


def test_phase_is_unwrapped_past_minus_180_deg():
    f = grid(0.01, 4.0)
    s = SecondOrder(fn=1.0, zeta=0.3)
    H = s.H(f) * np.exp(-2j * np.pi * f * 0.4)  # plus a 0.4 s dead time
    assert phase_at(f, H, 3.0) == pytest.approx(s.phase(3.0) - 360 * 3.0 * 0.4, abs=0.01)
    assert frequency_at_phase(f, H, -360.0) > frequency_at_phase(f, H, -180.0) > 0.5


def test_phase_metrics_are_nan_when_undefined():
    f = grid(0.01)
    first_order = 1.0 / (1 + 1j * f / 0.8)
    assert math.isnan(frequency_at_phase(f, first_order, -90.0))
    assert math.isnan(phase_at(f, first_order, 5.0))
    assert math.isnan(equivalent_time_lag(f[f < 0.9], first_order[f < 0.9]))


def test_bad_input_is_an_analysis_error():
    f = grid(0.1)
    H = SecondOrder().H(f)
    H[0] = np.nan
    with pytest.raises(AnalysisError, match="must be finite") as err:
        phase_at(f, H)
    assert "usable band" in err.value.hint
    with pytest.raises(AnalysisError, match="same length"):
        peak_frequency(f, H[:-1])
    with pytest.raises(AnalysisError, match="strictly increasing"):
        bandwidth_3db(f[::-1], SecondOrder().H(f))


def test_registry_calls_every_metric_with_its_options():
    f = grid(1 / 32)
    H = SecondOrder(zeta=0.3).H(f)
    for name, m in FREQUENCY_METRICS.items():
        assert m.kind == "frequency" and m.unit in {"gain", "Hz", "1", "deg", "s"}
        v = m.func(f, H, **m.options)
        assert isinstance(v, float) and math.isfinite(v), name


# --------------------------------------------------------------------------- validity limit

def test_validity_limit_is_where_the_curve_leaves_the_band():
    f = np.linspace(0, 3, 61)  # 0.05 Hz
    sim = 1.0 + 0.1 * f
    lower, upper = np.full(f.size, 0.9), np.full(f.size, 1.2)
    # sim crosses the upper bound at 2 Hz; the margin is linear, interpolation exact
    assert validity_limit(f, sim, lower, upper, (0.2, 2.6)) == pytest.approx(2.0, abs=1e-12)
    assert validity_limit(f, sim, lower, upper, (0.2, 1.5)) == 1.5  # inside all the way
    assert math.isnan(validity_limit(f, sim + 0.5, lower, upper, (0.2, 2.6)))  # out at start
    # outside below the declared range does not count; a gap later does not come back
    sim2 = np.where(f < 0.2, 5.0, np.where((f > 1.0) & (f < 1.3), 5.0, 1.0))
    lim = validity_limit(f, sim2, lower, upper, (0.2, 2.6))
    assert 1.0 <= lim <= 1.05
    sim3 = sim.copy()
    sim3[30] = np.nan  # 1.5 Hz: NaN counts as outside
    assert validity_limit(f, sim3, lower, upper, (0.2, 2.6)) == pytest.approx(f[29])


def test_validity_limit_rejects_mismatched_curves():
    f = np.linspace(0, 3, 61)
    with pytest.raises(AnalysisError, match="same length"):
        validity_limit(f, f[:-1], f, f, (0.2, 2.0))
    with pytest.raises(AnalysisError, match="holds no frequency"):
        validity_limit(f, f, f - 1, f + 1, (5.0, 6.0))


@SETTINGS
@given(slope=st.floats(0.01, 10.0), f_exit=st.floats(0.4, 2.4), up=st.booleans())
def test_validity_limit_finds_a_linear_exit(slope, f_exit, up):
    f = np.linspace(0, 3, 97)
    sign = 1.0 if up else -1.0
    sim = sign * slope * (f - f_exit)  # leaves [-1e-3 ... ] through 0 at f_exit
    lower = np.full(f.size, -1e9 if up else 0.0)
    upper = np.full(f.size, 0.0 if up else 1e9)
    lim = validity_limit(f, sim, lower, upper, (0.3, 2.5))
    assert lim == pytest.approx(f_exit, abs=1e-9)


# --------------------------------------------------------------------------- end to end

def test_metrics_of_the_estimated_single_track_response_match_the_closed_form():
    """Sweep -> cut -> window -> FFT ratio -> average -> metrics, 3 runs: the metric of the
    estimate is within what the gain/phase tolerance of test_spectral allows (0.2 %, 0.1 deg)."""
    dt = 0.01
    t = np.arange(round(36.0 / dt) + 1) * dt
    runs = {"r": [], "ay": []}
    for a in (0.8, 1.0, 1.2):
        u = sweep_input(t, a * math.radians(35))
        r, ay = simulate(t, u)
        span = effective_span(t, u)
        for out, y in (("r", r), ("ay", ay)):
            t_cut, (uc, yc) = cut_run(t, span, u, y, margin=1.0)
            runs[out].append((t_cut, uc, yc))
    for k, out in enumerate(("r", "ay")):
        f, Hs = transfer_functions(runs[out], window="sweep", n_fft=8192)
        sel = (f >= 0.2) & (f <= 2.0)
        f, Hs = f[sel], Hs[:, sel]
        gain, glo, ghi, phase, plo, phi = gain_phase_intervals(Hs)
        np.testing.assert_allclose(ghi - glo, 0, atol=1e-6 * gain.max())  # identical runs
        H = Hs.mean(axis=0)
        hc = closed_form(f)[k]
        hd = sampled_truth(f)[k]
        assert phase_at(f, H) == pytest.approx(phase_at(f, hc), abs=0.1)
        assert phase_at(f, H) == pytest.approx(phase_at(f, hd), abs=0.03)
        assert equivalent_time_lag(f, H) == pytest.approx(equivalent_time_lag(f, hc), abs=3e-4)
        assert steady_state_gain(f, H) == pytest.approx(steady_state_gain(f, hc), rel=2e-3)
        if out == "r":  # yaw rate: no peak, falls 3 dB at about 1.7 Hz, -45 deg near 1.66 Hz
            assert math.isnan(peak_frequency(f, H))
            fb, fb_true = bandwidth_3db(f, H), bandwidth_3db(f, hc)
            assert 1.5 < fb_true < 1.9 and fb == pytest.approx(fb_true, abs=0.01)
            fx = frequency_at_phase(f, H, -45.0)
            assert fx == pytest.approx(frequency_at_phase(f, hc, -45.0), abs=0.01)
