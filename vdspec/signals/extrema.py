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
from bisect import bisect_left
from dataclasses import dataclass
from itertools import accumulate

import numpy as np

from vdspec.errors import AnalysisError
from vdspec.signals.steady_state import check_record

__all__ = ["Extrema", "estimate_noise", "extrema_of", "find_extrema"]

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
    return float(MAD_TO_STD * _median(np.abs(d3 - _median(d3))) / math.sqrt(20.0))


def _median(a: np.ndarray) -> float:
    """``np.median`` of a finite 1-D array (the same value: the middle order statistic, or the
    mean of the two middle ones), without its NaN handling."""
    k = a.size // 2
    if a.size % 2:
        return float(np.partition(a, k)[k])
    part = np.partition(a, (k - 1, k))
    return (float(part[k - 1]) + float(part[k])) / 2.0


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


def _thin(idx: np.ndarray, y: np.ndarray, kind: int, sep: int) -> list[int]:
    """Keep, most extreme first (``kind * y`` highest), the peaks with no kept peak closer
    than ``sep`` samples; in time order."""
    if sep <= 1 or idx.size < 2:
        return idx.tolist()
    order = np.lexsort((idx, -(kind * y[idx])))  # highest first, earlier first on ties
    kept: list[int] = []
    for i in idx[order].tolist():
        if all(abs(i - k) >= sep for k in kept):
            kept.append(i)
    return sorted(kept)


def _peaks(y: np.ndarray, threshold: float) -> tuple[np.ndarray, np.ndarray]:
    """Indices and prominences of the peaks of ``y`` with a prominence of at least
    ``threshold``: those of ``scipy.signal.find_peaks(y, prominence=threshold)`` (the same
    local maxima and prominence search), without its handling of the other conditions."""
    from scipy.signal import find_peaks, peak_prominences

    peaks = find_peaks(y)[0]
    prominence = peak_prominences(y, peaks)[0]
    keep = prominence >= threshold
    return peaks[keep], prominence[keep]


def _fit(t: np.ndarray, y: np.ndarray, c: int, kind: int, h: int) -> tuple[float, float, float]:
    """Vertex offset (samples from ``c``), time and value of the least-squares parabola through
    samples c-h..c+h (``x`` in samples from ``c``); offset inf if it opens the wrong way.

    Closed form: the normal equations in the basis ``p = x**2 - mean(x**2)``, ``x``, ``1``, which
    is orthogonal on a symmetric window (a near-diagonal 3 x 3 system, solved by Cramer's rule),
    so ``y = a2 p + a1 x + a0``; the same parabola as `np.polyfit` to rounding
    (tests/test_extrema.py)."""
    d = t[c + 1] - t[c]
    basis = np.ones((3, 2 * h + 1))
    x = np.divide(t[c - h:c + h + 1] - t[c], d, out=basis[1])
    x2 = x * x
    m = float(x2.sum()) / x.size
    np.subtract(x2, m, out=basis[0])
    # Gram matrix [[spp spx sp] [spx sxx sx] [sp sx n]] and right-hand side (bp, bx, b1)
    (spp, spx, sp), (_, sxx, sx), (_, _, n) = (basis @ basis.T).tolist()
    bp, bx, b1 = (basis @ y[c - h:c + h + 1]).tolist()
    m0 = sxx * n - sx * sx  # cofactors
    m1 = spx * n - sx * sp
    m2 = spx * sx - sxx * sp
    det = spp * m0 - spx * m1 + sp * m2
    a2 = (bp * m0 - bx * m1 + b1 * m2) / det
    a1 = (spp * (bx * n - sx * b1) - spx * (bp * n - sp * b1) + sp * (bp * sx - sp * bx)) / det
    a0 = (spp * (sxx * b1 - bx * sx) - spx * (spx * b1 - bx * sp) + sp * (spx * bx - sxx * bp)) / det
    if not a2 * kind < 0:
        return math.inf, _NAN, _NAN
    xv = -a1 / (2.0 * a2)
    return xv, float(t[c] + xv * d), float(a0 + a2 * (xv * xv - m) + a1 * xv)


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
        cs = list(accumulate(y[w0:w1].tolist(), initial=0.0))  # sums in the order of np.cumsum
        if w0 == a - h and w1 == b + h + 1:  # no window cut by the record's ends
            m = 2 * h + 1
            avg = [(cs[j + m] - cs[j]) / m for j in range(b - a + 1)]
        else:
            avg = [(cs[min(centre + h + 1, w1) - w0] - cs[max(centre - h, w0) - w0])
                   / (min(centre + h + 1, w1) - max(centre - h, w0)) for centre in range(a, b + 1)]
        # the first centre of the most extreme average
        c = a + (max if kind > 0 else min)(range(len(avg)), key=avg.__getitem__)
    for _ in range(2):
        hh = min(h, c - lo, hi - c, c, y.size - 1 - c)
        if hh < 1:
            break
        xv, tv, vv = _fit(t, y, c, kind, hh)
        if abs(xv) <= hh:
            return tv, vv
        if not math.isfinite(xv):
            break
        c = min(max(c + min(max(round(xv), -hh), hh), lo), hi)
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
    return extrema_of(t, y, noise, prominence, floor, min_separation, fit_width, noise_floor)


def extrema_of(t: np.ndarray, y: np.ndarray, noise: float | None = None, prominence: float = 10.0,
               floor: float = 0.01, min_separation: float = 0.1, fit_width: float = 0.2,
               noise_floor: float = 0.0) -> Extrema:
    """`find_extrema` of a record that `check_record` has passed (float arrays, finite,
    uniform): the checks are not repeated for each part of one record."""
    _check_options(noise, prominence, floor, min_separation, fit_width, noise_floor)
    n = y.size
    dt = (t[-1] - t[0]) / (n - 1)
    sigma = max(estimate_noise(y), float(noise_floor)) if noise is None else float(noise)
    threshold = max(prominence * sigma, floor * float(np.ptp(y)))
    empty = np.zeros(0)
    if threshold <= 0 or n < 3:  # a constant signal has no extrema
        return Extrema(empty, empty, empty.astype(np.int8), empty.astype(np.int64), empty,
                       float(threshold), sigma)
    imax, pmax = _peaks(y, threshold)
    imin, pmin = _peaks(-y, threshold)
    prom = dict(zip(imax.tolist(), pmax.tolist(), strict=True))
    prom.update(zip(imin.tolist(), pmin.tolist(), strict=True))
    every = sorted(prom)  # bounds of the fit windows (step 6)
    sep = int(round(min_separation / dt))
    peaks = sorted([(i, 1) for i in _thin(imax, y, 1, sep)] + [(i, -1) for i in _thin(imin, y, -1, sep)])
    keep_i: list[int] = []
    keep_k: list[int] = []
    for i, k in peaks:
        if keep_k and keep_k[-1] == k:  # same kind twice in a row: keep the more extreme
            if k * y[i] > k * y[keep_i[-1]]:
                keep_i[-1] = i
            continue
        keep_i.append(i)
        keep_k.append(k)
    h0 = max(1, int(round(fit_width / (2.0 * dt))))
    refined = []
    for i, k in zip(keep_i, keep_k, strict=True):
        p = bisect_left(every, i)
        lo = (i + every[p - 1] + 1) // 2 if p > 0 else 0
        hi = (i + every[p + 1]) // 2 if p + 1 < len(every) else n - 1
        refined.append(_refine(t, y, i, k, h0, lo, hi))
    times = np.array([r[0] for r in refined], dtype=float)
    values = np.array([r[1] for r in refined], dtype=float)
    idx = np.array(keep_i, dtype=np.int64)
    kind = np.array(keep_k, dtype=np.int8)
    return Extrema(times, values, kind, idx, np.array([prom[i] for i in keep_i], dtype=float),
                   float(threshold), sigma)
