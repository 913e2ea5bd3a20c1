"""Extrema of noisy signals (seed 4.5.1: the extrema of a double lane change; fig. 4.23).

The rule, on a uniformly sampled record:

1. Noise level ``sigma``: given, or estimated by `estimate_noise` (robust, from third
   differences; white noise assumed), but at least ``noise_floor``.
2. Threshold ``P = max(prominence * sigma, floor * (max(y) - min(y)))``. The floor keeps the
   numerical ripple of a noise-free (simulated) signal from counting.
3. Maxima are the peaks of ``y`` and minima the peaks of ``-y`` whose topographic prominence
   (``scipy.signal.find_peaks``) is at least ``P``. A sample at either end of the record is
   never an extremum (the turn is not observed).
4. Minimum separation: of two extrema of the same kind closer than ``min_separation``, the more
   extreme one is kept (greedy, most extreme first).
5. Alternation: of consecutive extrema of the same kind, the more extreme one is kept. With one
   threshold for both signs this only acts at the record ends and after step 4.
6. Refinement: a least-squares parabola through the samples within ``fit_width / 2`` of the
   discrete extremum (at least 3 samples, never beyond half-way to a neighbouring peak of
   either kind that passed step 3)
   gives the time and value of its vertex. Noise can make a sample a few steps off the turn
   the highest, so the window is centred on the extremum of the moving average over the same
   number of samples near the discrete one. If the parabola opens the wrong way or its vertex
   stays outside the window, the sample itself is kept.

Why the default ``prominence = 10``: a local maximum that noise makes on a flat stretch rises
above the lower of its two bases by at most the range of the noise, about 6-7 sigma over 1000
samples of white noise; a real turn of the steering is tens to thousands of sigma. Why
``fit_width = 0.2 s``: over +-0.1 s a 0.7 Hz wave bends by 10 % of its amplitude, enough to fix
the parabola's curvature against noise of 2 % of the amplitude (time scatter about 0.004 s,
value scatter below the noise); a narrower fit loses the curvature in the noise and the time
scatters by several samples. The price is a bias of the value of about ``(w h)**4 / 280`` of
the amplitude (``w`` the angular frequency, ``h`` the half-width): 1.5e-4 at 0.7 Hz. With
``fit_width = 0`` the three samples around the discrete extremum are used (no smoothing,
value error ~ dt**3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vdspec.errors import AnalysisError
from vdspec.signals.steady_state import check_record

__all__ = ["Extrema", "estimate_noise", "find_extrema"]

_NAN = float("nan")

#: 1 / Phi^-1(3/4): turns a median absolute deviation into a Gaussian standard deviation.
MAD_TO_STD = 1.482602218505602


@dataclass(frozen=True)
class Extrema:
    """Extrema of a signal in time order (arrays of equal length)."""

    t: np.ndarray  # refined times (s)
    value: np.ndarray  # refined values (signal unit)
    kind: np.ndarray  # +1 maximum, -1 minimum
    index: np.ndarray  # sample index of the discrete extremum
    prominence: np.ndarray  # prominence of the discrete extremum (signal unit)
    threshold: float  # the prominence threshold P that was applied
    noise: float  # the noise standard deviation sigma used for P

    def __len__(self) -> int:
        return int(self.t.size)

    def select(self, mask) -> Extrema:
        """The extrema where ``mask`` (boolean array or index array) selects."""
        return Extrema(self.t[mask], self.value[mask], self.kind[mask], self.index[mask],
                       self.prominence[mask], self.threshold, self.noise)


def estimate_noise(y) -> float:
    """Standard deviation of white noise on a smooth signal, from third differences:
    ``MAD(diff(y, 3)) * 1.4826 / sqrt(20)`` (a third difference of white noise has variance
    20 sigma**2; a smooth signal adds ``y''' dt**3``, negligible at 100 Hz). 0 for fewer than
    4 samples. Low-pass filtered noise is underestimated, and so is any noise sampled finer than
    it is independent (a 100 Hz record interpolated to 1 kHz gives about 1e-16): pass the noise
    level instead, or a ``noise_floor`` to `find_extrema` (e.g. the std over a steady interval)."""
    y = np.asarray(y, dtype=float)
    if y.size < 4:
        return 0.0
    d3 = np.diff(y, 3)
    return float(MAD_TO_STD * np.median(np.abs(d3 - np.median(d3))) / math.sqrt(20.0))


def _check_options(noise, prominence, floor, min_separation, fit_width, noise_floor=0.0) -> None:
    def bad(name, value, what, example):
        raise AnalysisError(f"{name} must be {what}, got {value!r}", hint=example)

    if noise is not None and not (math.isfinite(noise) and noise >= 0):
        bad("noise", noise, "a finite standard deviation >= 0 in signal units, or None",
            "pass None to estimate it from the signal")
    if not (math.isfinite(noise_floor) and noise_floor >= 0):
        bad("noise_floor", noise_floor, "a finite standard deviation >= 0 in signal units",
            "e.g. the standard deviation over a steady interval; 0 for none")
    if not (math.isfinite(prominence) and prominence > 0):
        bad("prominence", prominence, "a positive number of noise standard deviations",
            "the default is 10")
    if not (math.isfinite(floor) and 0 <= floor < 1):
        bad("floor", floor, "a fraction of the signal range in [0, 1)", "the default is 0.01")
    if not (math.isfinite(min_separation) and min_separation >= 0):
        bad("min_separation", min_separation, "a duration >= 0 in s", "the default is 0.1 s")
    if not (math.isfinite(fit_width) and fit_width >= 0):
        bad("fit_width", fit_width, "a duration >= 0 in s (0: 3-sample parabola)",
            "the default is 0.1 s")


def _thin(idx: np.ndarray, height: np.ndarray, sep: int) -> np.ndarray:
    """Keep, most extreme first, the peaks with no kept peak closer than ``sep`` samples."""
    if sep <= 1 or idx.size < 2:
        return idx
    order = np.lexsort((idx, -height[idx]))  # highest first, earlier first on ties
    kept: list[int] = []
    for i in idx[order]:
        if all(abs(int(i) - k) >= sep for k in kept):
            kept.append(int(i))
    return np.array(sorted(kept), dtype=np.int64)


def _fit(t: np.ndarray, y: np.ndarray, c: int, kind: int, h: int) -> tuple[float, float, float]:
    """Vertex offset (samples from ``c``), time and value of the least-squares parabola through
    samples c-h..c+h; offset inf if it opens the wrong way."""
    x = (t[c - h:c + h + 1] - t[c]) / (t[c + 1] - t[c])
    c2, c1, c0 = np.polyfit(x, y[c - h:c + h + 1], 2)
    if not c2 * kind < 0:
        return math.inf, _NAN, _NAN
    xv = -c1 / (2.0 * c2)
    return xv, float(t[c] + xv * (t[c + 1] - t[c])), float(c0 - c1 * c1 / (4.0 * c2))


def _refine(t: np.ndarray, y: np.ndarray, k: int, kind: int, h: int, lo: int,
            hi: int) -> tuple[float, float]:
    """Time and value of the extremum near sample ``k`` (see module doc, step 6).

    Noise can make a sample a few steps off the turn the highest, so the fit window is centred
    on the extremum of the moving average over 2h+1 samples within h of ``k`` (and moved once
    more to the vertex if that lies outside). Samples ``lo..hi`` bound the window (half-way to
    the neighbouring extrema)."""
    c = k
    if h > 1:
        a, b = max(lo, k - h), min(hi, k + h)
        w0, w1 = max(0, a - h), min(y.size, b + h + 1)
        cs = np.concatenate(([0.0], np.cumsum(y[w0:w1])))
        centres = np.arange(a, b + 1)
        left = np.maximum(centres - h, w0) - w0
        right = np.minimum(centres + h + 1, w1) - w0
        avg = (cs[right] - cs[left]) / (right - left)
        c = int(centres[np.argmax(kind * avg)])
    for _ in range(2):
        hh = min(h, c - lo, hi - c, c, y.size - 1 - c)
        if hh < 1:
            break
        xv, tv, vv = _fit(t, y, c, kind, hh)
        if abs(xv) <= hh:
            return tv, vv
        if not math.isfinite(xv):
            break
        c = min(max(c + int(np.clip(round(xv), -hh, hh)), lo), hi)
    return float(t[k]), float(y[k])  # keep the sample


def find_extrema(t, y, noise: float | None = None, prominence: float = 10.0,
                 floor: float = 0.01, min_separation: float = 0.1,
                 fit_width: float = 0.2, noise_floor: float = 0.0) -> Extrema:
    """Maxima and minima of ``y`` that noise cannot create (rule in the module doc).

    ``noise``: standard deviation of the noise in signal units (None: `estimate_noise`);
    ``noise_floor``: least noise level (signal units) when it is estimated. The third-difference
    estimate sees only noise that is independent from sample to sample: a record resampled
    finer (interpolated, low-passed) gets an estimate near 0 and its noise turns at 1 kHz pass
    the 1 % floor. A floor from the standard deviation over a steady interval (a time average,
    the same at every rate) keeps the threshold a property of the signal (issue 12, item 9);
    ``prominence``: threshold in units of it; ``floor``: least threshold as a fraction of the
    signal range; ``min_separation`` (s) between extrema of one kind; ``fit_width`` (s): width
    of the parabola fit. ``t`` must be uniformly sampled. Returns extrema in time order.
    """
    t, y = check_record(t, y)
    _check_options(noise, prominence, floor, min_separation, fit_width, noise_floor)
    n = y.size
    dt = (t[-1] - t[0]) / (n - 1)
    sigma = max(estimate_noise(y), float(noise_floor)) if noise is None else float(noise)
    threshold = max(prominence * sigma, floor * float(np.ptp(y)))
    empty = np.zeros(0)
    if threshold <= 0 or n < 3:  # a constant signal has no extrema
        return Extrema(empty, empty, empty.astype(np.int8), empty.astype(np.int64), empty,
                       float(threshold), sigma)
    from scipy.signal import find_peaks

    imax, pmax = find_peaks(y, prominence=threshold)
    imin, pmin = find_peaks(-y, prominence=threshold)
    prom = np.zeros(n)
    prom[imax] = pmax["prominences"]
    prom[imin] = pmin["prominences"]
    every = np.sort(np.concatenate((imax, imin)))  # bounds of the fit windows (step 6)
    sep = int(round(min_separation / dt))
    imax = _thin(imax, y, sep)
    imin = _thin(imin, -y, sep)
    idx = np.concatenate((imax, imin))
    kind = np.concatenate((np.ones(imax.size, np.int8), -np.ones(imin.size, np.int8)))
    order = np.argsort(idx, kind="stable")
    idx, kind = idx[order], kind[order]
    keep_i: list[int] = []
    keep_k: list[int] = []
    for i, k in zip(idx.tolist(), kind.tolist(), strict=True):
        if keep_k and keep_k[-1] == k:  # same kind twice in a row: keep the more extreme
            if k * y[i] > k * y[keep_i[-1]]:
                keep_i[-1] = i
            continue
        keep_i.append(i)
        keep_k.append(k)
    idx = np.array(keep_i, dtype=np.int64)
    kind = np.array(keep_k, dtype=np.int8)
    h0 = max(1, int(round(fit_width / (2.0 * dt))))
    times = np.empty(idx.size)
    values = np.empty(idx.size)
    pos = np.searchsorted(every, idx)
    for j, (i, k) in enumerate(zip(idx.tolist(), kind.tolist(), strict=True)):
        p = int(pos[j])
        lo = (i + int(every[p - 1]) + 1) // 2 if p > 0 else 0
        hi = (i + int(every[p + 1])) // 2 if p + 1 < every.size else n - 1
        times[j], values[j] = _refine(t, y, i, k, h0, lo, hi)
    return Extrema(times, values, kind, idx, prom[idx], float(threshold), sigma)
