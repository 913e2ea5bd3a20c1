"""Student-t intervals, EDZ and MVW (seed 4.3.2, fig. 4.7)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from vdspec.errors import AnalysisError
from vdspec.stats import Interval, ValidityWindow, edz, mvw, t_interval


@pytest.mark.parametrize("n", [2, 3, 10, 57])
@pytest.mark.parametrize("confidence", [0.9, 0.95, 0.99])
def test_t_interval_matches_scipy(n, confidence):
    values = np.random.default_rng(n).normal(0.28, 0.012, n)
    iv = t_interval(values, confidence)
    lo, hi = stats.t.interval(confidence, n - 1, loc=values.mean(), scale=stats.sem(values))
    assert isinstance(iv, Interval) and iv.n == n
    assert iv.mean == pytest.approx(values.mean(), rel=1e-14)
    assert iv.lower == pytest.approx(lo, rel=1e-12) and iv.upper == pytest.approx(hi, rel=1e-12)
    assert iv.half_width == pytest.approx((hi - lo) / 2, rel=1e-12)
    assert iv.std == pytest.approx(values.std(ddof=1), rel=1e-14)


def test_t_interval_of_constant_values_has_zero_width():
    iv = t_interval([0.5, 0.5, 0.5])
    assert (iv.lower, iv.mean, iv.upper, iv.half_width) == (0.5, 0.5, 0.5, 0.0)


def test_t_interval_errors():
    with pytest.raises(AnalysisError) as exc:
        t_interval([0.3])
    assert "an interval needs at least 2 runs, got 1" in exc.value.message
    assert "add runs" in exc.value.hint
    with pytest.raises(AnalysisError, match=r"2 of 5 values are NaN"):
        t_interval([0.1, np.nan, 0.2, np.nan, 0.3])
    with pytest.raises(AnalysisError, match=r"peak_time: 1 of 3 values are NaN"):
        t_interval([0.1, np.nan, 0.2], what="peak_time")
    with pytest.raises(AnalysisError, match="confidence must lie"):
        t_interval([0.1, 0.2], confidence=1.0)


def test_edz_columns_equal_t_interval():
    rng = np.random.default_rng(7)
    runs = 10
    grid = np.linspace(-1, 3, 401)
    matrix = np.sin(grid)[None, :] + rng.normal(0, 0.05, (runs, grid.size))
    mean, lower, upper = edz(matrix, 0.95)
    assert mean.shape == lower.shape == upper.shape == grid.shape
    for j in range(0, grid.size, 37):
        iv = t_interval(matrix[:, j], 0.95)
        assert mean[j] == pytest.approx(iv.mean, rel=1e-13, abs=1e-15)
        assert lower[j] == pytest.approx(iv.lower, rel=1e-12, abs=1e-15)
        assert upper[j] == pytest.approx(iv.upper, rel=1e-12, abs=1e-15)


def test_edz_nan_columns_and_errors():
    m = np.ones((3, 5))
    m[1, 2] = np.nan
    mean, lower, upper = edz(m)
    assert np.isnan([mean[2], lower[2], upper[2]]).all()
    assert np.isfinite(np.delete(mean, 2)).all()
    with pytest.raises(AnalysisError, match="at least 2 runs, got 1"):
        edz(np.ones((1, 5)))
    with pytest.raises(AnalysisError, match="2-D array"):
        edz(np.ones(5))


def test_mvw_is_two_intervals():
    rng = np.random.default_rng(3)
    times, values = rng.normal(0.32, 0.05, 10), rng.normal(-0.233, 0.02, 10)
    w = mvw(times, values, 0.95)
    assert isinstance(w, ValidityWindow)
    assert w.t == t_interval(times, 0.95) and w.value == t_interval(values, 0.95)
    with pytest.raises(AnalysisError, match="one time and one value per run"):
        mvw(times, values[:-1])
    with pytest.raises(AnalysisError, match="MVW times: 1 of 10 values are NaN"):
        mvw(np.where(np.arange(10) == 3, np.nan, times), values)


def test_half_width_shrinks_in_expectation():
    # Runs drawn from one seeded population: the expected half width
    # E[hw_n] = t.ppf(0.975, n-1) * c4(n) * sigma / sqrt(n) decreases with n, by at least 2.8 %
    # per added run for n <= 20. With 4000 repetitions the Monte Carlo error of the mean half
    # width is sqrt(1 - c4^2) / c4 / sqrt(4000) <= 1.2 % (n = 2) and 0.3 % at n = 20, and the
    # prefixes share their draws, so the seeded sequence must decrease too.
    reps = 4000
    draws = np.random.default_rng(2012).normal(0.0, 1.0, (20, reps))  # runs x repetitions
    mean_hw = []
    for n in range(2, 21):
        mean, _, upper = edz(draws[:n])  # one t interval per column (see the EDZ test)
        mean_hw.append(float(np.mean(upper - mean)))
    assert np.all(np.diff(mean_hw) < 0)
    for n, hw in zip(range(2, 21), mean_hw, strict=True):
        c4 = math.sqrt(2 / (n - 1)) * math.gamma(n / 2) / math.gamma((n - 1) / 2)
        expected = stats.t.ppf(0.975, n - 1) * c4 / math.sqrt(n)
        mc_rel = math.sqrt(1 - c4**2) / c4 / math.sqrt(reps)
        assert hw == pytest.approx(expected, rel=4 * mc_rel)
