"""Steady-state detection (seed 4.3.2, steps 1-7, eq. 4.1-4.3)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from vdspec.errors import AnalysisError
from vdspec.signals import steady_state_intervals, steady_state_mask


def naive_mask(t, y, window=1.0, increment=0.1, confidence=0.95):
    """Direct transcription of the seed's steps, one test interval at a time (O(n * window))."""
    dt = (t[-1] - t[0]) / (len(t) - 1)
    n1 = int(round(window / dt)) // 2
    step = max(1, int(round(increment / dt)))
    c = stats.t.ppf(confidence, n1 - 1)  # eq. 4.1
    n = len(y)
    starts = list(range(0, n - 2 * n1 + 1, step))
    if starts[-1] != n - 2 * n1:
        starts.append(n - 2 * n1)
    mask = np.zeros(n, dtype=bool)
    for s in starts:
        a, b = y[s:s + n1], y[s + n1:s + 2 * n1]
        mu1, mu2 = a.mean(), b.mean()
        h1 = c * a.std(ddof=1) / np.sqrt(n1)  # eq. 4.2
        h2 = c * b.std(ddof=1) / np.sqrt(n1)
        if mu1 - h1 <= mu2 <= mu1 + h1 and mu2 - h2 <= mu1 <= mu2 + h2:  # eq. 4.3 both ways
            mask[s:s + 2 * n1] = True
    return mask


def signal(seed, n=3000, dt=0.01):
    """Noise on steps, a ramp and a slow sine: a mix of steady and unsteady parts."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    y = (0.3 * (t > 5) + 0.05 * np.clip(t - 12, 0, 4) + 0.02 * np.sin(0.5 * t)
         + rng.normal(0, 0.01, n))
    return t, y


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("window,increment,confidence",
                         [(1.0, 0.1, 0.95), (0.5, 0.03, 0.9), (2.0, 0.25, 0.99), (0.07, 0.01, 0.95)])
def test_mask_matches_naive_transcription(seed, window, increment, confidence):
    t, y = signal(seed)
    got = steady_state_mask(t, y, window, increment, confidence)
    want = naive_mask(t, y, window, increment, confidence)
    assert got.dtype == bool and got.shape == y.shape
    assert np.array_equal(got, want)
    if window >= 0.5:  # (a 6-sample window accepts nearly everything: noise dominates)
        assert 0.2 < got.mean() < 0.98  # the mix really has both kinds of parts


def test_constant_signal_is_steady():
    t = np.arange(500) * 0.01
    for value in (0.0, 0.7, -1e5):
        y = np.full(t.size, value)
        assert steady_state_mask(t, y).all()
        assert steady_state_intervals(t, y) == [(0.0, 4.99)]


def test_zero_width_halves_compare_means_to_rounding():
    # Noise-free plateaus far from zero: every half has zero width, means differ by rounding.
    t = np.arange(2000) * 0.01
    y = 1e3 + np.where(t < 9.995, 0.0, 1e-3)
    mask = steady_state_mask(t, y)
    # the jump lies between two test intervals (starts every 10 samples), so both sides are
    # covered and the mask is all True, yet the intervals stay split at the jump
    assert mask.all()
    np.testing.assert_allclose(steady_state_intervals(t, y), [(0.0, 9.99), (10.0, 19.99)],
                               rtol=1e-12)
    # a tiny but real change in a zero-width half is not steady
    y2 = np.full(t.size, 1e3)
    y2[1000:1050] += 1e-6
    assert not steady_state_mask(t, y2)[1000:1050].all()


def test_ramp_step_intervals():
    dt = 0.01
    t = np.arange(0, 8, dt)
    y = np.clip((t - 3.0) / 0.1, 0, 1) * np.radians(40)
    mask = steady_state_mask(t, y)
    # intervals start every 10 samples: [200, 300) is the last one before the ramp (sample 300
    # is its corner, value 0) and [310, 410) the first after it
    assert np.array_equal(np.flatnonzero(~mask), np.arange(300, 310))
    (a0, a1), (b0, b1) = steady_state_intervals(t, y)
    assert (a0, b1) == (0.0, t[-1])
    assert a1 == pytest.approx(2.99) and b0 == pytest.approx(3.1)


def test_pure_ramp_is_never_steady():
    t = np.arange(0, 10, 0.01)
    rng = np.random.default_rng(3)
    y = 0.2 * t + rng.normal(0, np.radians(0.2), t.size)
    assert not steady_state_mask(t, y).any()
    assert steady_state_intervals(t, y) == []


def test_tail_is_tested():
    # 1010 samples: starts every 10 samples end at 900, the extra flush interval covers the tail
    t = np.arange(1010) * 0.01
    assert steady_state_mask(t, np.ones(t.size))[-10:].all()


def test_window_and_increment_rounding():
    t = np.arange(400) * 0.01
    y = np.random.default_rng(0).normal(size=t.size)
    # 0.995 s rounds to 100 samples (two halves of 50), like 1.0 s
    assert np.array_equal(steady_state_mask(t, y, window=0.995), steady_state_mask(t, y))
    # increments below one sample test every start
    assert np.array_equal(steady_state_mask(t, y, increment=1e-4),
                          naive_mask(t, y, increment=0.01))


@pytest.mark.parametrize("call,match", [
    (lambda t, y: steady_state_mask(t, y[:-1]), r"same length, got 1000 and 999"),
    (lambda t, y: steady_state_mask(t[::-1], y), r"strictly increasing"),
    (lambda t, y: steady_state_mask(np.where(np.arange(t.size) == 5, t[5] + 0.02, t), y),
     r"strictly increasing"),
    (lambda t, y: steady_state_mask(t * (1 + 0.01 * (t > 5)), y),
     r"uniformly sampled .*converted to sample counts"),
    (lambda t, y: steady_state_mask(t, np.where(t > 2, np.nan, y)), r"799 NaN"),
    (lambda t, y: steady_state_mask(t, y, window=0.04), r"only 4 samples.*longer than 4"),
    (lambda t, y: steady_state_mask(t, y, window=20.0), r"longer than the record"),
    (lambda t, y: steady_state_mask(t, y, confidence=95), r"confidence must lie"),
    (lambda t, y: steady_state_mask(t, y, increment=0.0), r"increment must be positive|positive"),
])
def test_input_checks(call, match):
    t = np.arange(1000) * 0.01
    y = np.zeros(t.size)
    with pytest.raises(AnalysisError, match=match) as exc:
        call(t, y)
    assert exc.value.hint  # every error says how to fix it


def test_uniform_check_tolerates_float_jitter():
    t = np.arange(1000) * 0.01 + 1234.5  # rounding of the grid stays far below 1e-6 * dt
    assert steady_state_mask(t, np.zeros(t.size)).all()
