"""Frequency-response estimation for sine-sweep and random-steer runs (seed 4.4.2, eq. 4.4-4.9,
fig. 4.12; ISO 7401).

Chain of one sine-sweep maneuver (its page in docs/maneuvers.md):

1. `effective_span` cuts each run at the zero crossings around its first and last lobe;
   `cut_run` keeps a margin around that span (record where it exists, zeros beyond it).
2. `sweep_window` (a `composite_hann` whose flanks lie in the margins) tapers the cut run.
3. `transfer_functions` zero-pads every run (measurement and simulation) to one length
   (`common_length`) and forms ``H = Y / U`` by FFT (eq. 4.5) on one frequency grid.
4. `average_transfer` averages real and imaginary parts over runs; `gain_phase_intervals`
   gives the mean gain and phase (eq. 4.6-4.7) and their Student-t intervals (eq. 4.8-4.9).
5. `coherence` (eq. 4.4, as MATLAB ``mscohere``) and `usable_band` give the band where the
   output follows the input (coherence >= 0.9 in the seed).

`h1_estimate` is the Welch estimator ``H1 = Pxy / Pxx`` for one long (random-steer) run.
`InputSpectra` holds one run's input spectra (its FFT and its Welch segment FFTs), computed once
for all of the run's outputs; the one-run functions above are built on it.

Arrays are plain numpy in SI (s, Hz, signal units); H is complex, output unit per input unit.
Phases are in deg (ISO 7401 and the seed quote phases and the 15 deg allowance in deg), unwrapped
along frequency. Undefined values are NaN (e.g. H where the input spectrum is exactly 0).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np

from vdspec.errors import AnalysisError
from vdspec.signals.steady_state import UNIFORM_RTOL, check_record, check_signal
from vdspec.stats import t_quantile

__all__ = [
    "InputSpectra",
    "average_transfer",
    "coherence",
    "common_length",
    "composite_hann",
    "cut_run",
    "effective_span",
    "gain_phase_intervals",
    "grid_step",
    "h1_estimate",
    "sweep_window",
    "transfer_function",
    "transfer_functions",
    "unwrapped_phase",
    "usable_band",
    "zero_pad",
]


# --------------------------------------------------------------------------- effective length

def _zero_crossings(t: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Times where ``u`` is 0 at a sample or changes sign between two (linear interpolation)."""
    at = t[u == 0.0]
    k = np.flatnonzero(u[:-1] * u[1:] < 0.0)
    between = t[k] - u[k] * (t[k + 1] - t[k]) / (u[k + 1] - u[k])
    return np.unique(np.concatenate([at, between]))


def effective_span(t, u, min_lobe: float = 0.2) -> tuple[float, float]:
    """Effective length of a sweep (seed 4.4.2/4.4.3): ``(t_start, t_end)``.

    The run is split into lobes between consecutive zero crossings of ``u`` (crossings linearly
    interpolated; a sample exactly 0 is a crossing). A lobe is a *maximum of the maneuver* when
    its peak ``|u|`` reaches ``min_lobe`` times the largest lobe peak, so the small lobes of
    sensor noise in a straight-ahead phase do not count. ``t_start`` is the last zero crossing
    before the first such maximum (the start of its lobe), ``t_end`` the first zero crossing
    after the last one (the end of its lobe). Only lobes bounded by crossings on both sides are
    considered: a record that starts or ends mid-lobe loses that partial lobe.
    ``u`` is the steering-wheel angle about straight ahead (remove an offset first).
    """
    t, u = check_record(t, u, name="u", uniform=False)
    if not 0.0 < min_lobe <= 1.0:
        raise AnalysisError(f"min_lobe must be a fraction in (0, 1], got {min_lobe!r}",
                            hint="e.g. min_lobe=0.2: lobes below 20 % of the largest are noise")
    c = _zero_crossings(t, u)
    if c.size == 0:
        raise AnalysisError(
            f"the steering-wheel angle never crosses zero: it stays between {u.min():.4g} and "
            f"{u.max():.4g} over {t[0]:.3g}..{t[-1]:.3g} s; the effective length of a sweep runs "
            "from the zero crossing before its first maximum to the one after its last",
            hint="check that the channel is the steering-wheel angle of a sine sweep and remove "
            "any offset (subtract the straight-ahead angle)")
    if c.size == 1:
        raise AnalysisError(
            f"the steering-wheel angle crosses zero only once (at {c[0]:.4g} s), so there is no "
            "complete lobe between two zero crossings to bound the sweep",
            hint="record the whole sweep, from straight ahead before it to straight ahead after")
    edges = np.searchsorted(t, c, side="left")  # lobe j: the samples c[j] <= t < c[j + 1]
    a = np.append(np.abs(u[: edges[-1]]), 0.0)  # (a 0 to end on: an empty last lobe)
    peaks = np.maximum.reduceat(a, edges[:-1])
    peaks[edges[:-1] == edges[1:]] = 0.0  # a lobe without samples
    top = float(peaks.max())
    if top == 0.0:
        raise AnalysisError(
            f"the steering-wheel angle is 0 between all of its {c.size} zero crossings: no lobe "
            "of the sweep was found", hint="check the steering-wheel angle channel")
    big = np.flatnonzero(peaks >= min_lobe * top)
    return float(c[big[0]]), float(c[big[-1] + 1])


def _sample_time(t) -> float:
    t = np.asarray(t, dtype=float)
    check_record(t, np.zeros_like(t), name="t")  # 1-D, finite, increasing, uniform
    return float((t[-1] - t[0]) / (t.size - 1))


def cut_run(t, span: tuple[float, float], *signals, margin: float = 1.0):
    """Cut ``signals`` (sampled on uniform ``t``) to ``span`` plus ``margin`` seconds each side.

    Returns ``(t_cut, [y_cut, ...])``. The cut runs from the last sample at or before
    ``span[0]`` and the first at or after ``span[1]``, each widened by ``round(margin / dt)``
    samples; where the record does not reach that far it is extended with zeros (the seed's
    "zero vectors", 4.4.3). Inside the record the recorded samples are kept: the output's decay
    after the last zero crossing of the input belongs to the response (the sine sweep in docs/maneuvers.md).
    """
    dt = _sample_time(t)
    t = np.asarray(t, dtype=float)
    t0, t1 = (float(v) for v in span)
    if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
        raise AnalysisError(f"span must be (t_start, t_end) with t_start < t_end, got {span!r}",
                            hint="compute it with effective_span(t, u)")
    if not margin >= 0.0:
        raise AnalysisError(f"margin must be >= 0 s, got {margin!r}",
                            hint="e.g. margin=1.0 (the seed pads 1 s each side)")
    m = int(round(margin / dt))
    i0 = max(int(np.searchsorted(t, t0 + 1e-9 * dt, side="right")) - 1, 0)
    i1 = min(int(np.searchsorted(t, t1 - 1e-9 * dt, side="left")), t.size - 1)
    start = i0 - m
    idx = np.arange(start, i1 + m + 1)
    lo, hi = max(start, 0), min(i1 + m + 1, t.size)  # the recorded part of the cut
    t_cut = t[i0] + dt * (idx - i0)
    out = []
    for k, y in enumerate(signals):
        y = np.asarray(y, dtype=float)
        if y.shape != t.shape:
            raise AnalysisError(f"signal {k} has shape {y.shape}, but t has {t.shape}",
                                hint="pass signals sampled on t")
        z = np.zeros(idx.size)
        z[lo - start:hi - start] = y[lo:hi]
        out.append(z)
    return t_cut, out


# --------------------------------------------------------------------------- window, padding

def composite_hann(n: int, segments: int) -> np.ndarray:
    """Composite 50 %-overlap Hann window of ``n`` samples (seed 4.4.3, fig. 4.12).

    The overlap-add of ``segments`` Hann windows of length ``2 h`` placed ``h`` apart, with
    ``h = (n - 1) / (segments + 1)`` samples: it rises over the first ``h`` samples, is exactly
    1 where two halves overlap (sin^2 + cos^2 = 1) and falls over the last ``h``. ``segments=1``
    is the symmetric Hann window; in general it equals a Tukey window with
    ``alpha = 2 / (segments + 1)``.
    """
    n, segments = int(n), int(segments)
    if n < 2:
        raise AnalysisError(f"a window needs at least 2 samples, got n={n}",
                            hint="pass the length of the cut run")
    if segments < 1:
        raise AnalysisError(f"segments must be at least 1, got {segments}",
                            hint="use sweep_window() to choose it from the run's margins")
    h = (n - 1) / (segments + 1)
    x = np.arange(n, dtype=float)
    j = np.floor(x / h).astype(int)
    w = np.zeros(n)
    for back in (2, 1, 0):  # x lies in segments j-1 and j; j-2 guards rounding of floor
        jj = j - back
        pos = x - jj * h
        use = (jj >= 0) & (jj < segments) & (pos >= 0.0) & (pos <= 2.0 * h)
        w[use] += np.sin(0.5 * np.pi * pos[use] / h) ** 2
    return w


def sweep_window(t, span: tuple[float, float] | None = None, u=None,
                 flank: float = 0.5) -> np.ndarray:
    """`composite_hann` for a run cut with a margin (`cut_run`; seed 4.4.3, fig. 4.12): the
    window reaches 1 before the first zero crossing ``span[0]`` and starts to fall after the
    last one ``span[1]``. Its flanks are ``flank`` times the shorter margin long (default half:
    rise in the outer half of the front margin, fall in the outer half of the back margin, so
    the output's decay right after the input's last zero crossing is not tapered); the number
    of segments is the smallest that fits. ``span`` defaults to ``effective_span(t, u)``."""
    dt = _sample_time(t)
    t = np.asarray(t, dtype=float)
    if span is None:
        if u is None:
            raise AnalysisError("sweep_window needs the span or the steering-wheel angle u",
                                hint="pass span=effective_span(t, u) or u=...")
        span = effective_span(t, u)
    if not 0.0 < flank <= 1.0:
        raise AnalysisError(f"flank must be a fraction of the margin in (0, 1], got {flank!r}",
                            hint="e.g. flank=0.5")
    room = min(span[0] - t[0], t[-1] - span[1]) / dt  # margin in samples
    hop = math.floor(flank * room + 1e-6)
    if hop < 1:
        raise AnalysisError(
            f"the run has no margin around its effective span {span[0]:.4g}..{span[1]:.4g} s "
            f"(record {t[0]:.4g}..{t[-1]:.4g} s), so the window cannot reach its maximum before "
            "the first zero crossing", hint="cut the run with cut_run(..., margin=1.0)")
    segments = max(math.ceil((t.size - 1) / hop - 1e-9) - 1, 1)
    return composite_hann(t.size, segments)


def zero_pad(y, n: int) -> np.ndarray:
    """``y`` followed by zeros up to ``n`` samples (seed 4.4.2: "zero pad the rest of the
    measurements" to the longest). Position does not matter for H = Y/U as long as input and
    output are padded alike."""
    y = np.asarray(y)
    n = int(n)
    if y.ndim != 1:
        raise AnalysisError(f"zero_pad expects a 1-D array, got shape {y.shape}",
                            hint="pad one signal at a time")
    if n < y.size:
        raise AnalysisError(
            f"cannot zero-pad {y.size} samples to n={n}: n must be at least the run's length",
            hint="pad every run to the longest one: n = common_length([...])[0]")
    out = np.zeros(n, dtype=np.result_type(y.dtype, float))
    out[: y.size] = y
    return out


def common_length(ts: Sequence, duration: float | None = None) -> tuple[int, float]:
    """``(n_fft, dt)`` shared by runs with time vectors ``ts``: one sample time for all (else
    AnalysisError naming the rates) and the longest run's length, or ``round(duration / dt)``
    samples (e.g. the seed's 32 s) when given (it must not be shorter than any run)."""
    ts = list(ts)
    if not ts:
        raise AnalysisError("no runs given", hint="pass the time vector of every run")
    dts = []
    for k, t in enumerate(ts):
        try:
            dts.append(_sample_time(t))
        except AnalysisError as err:
            raise AnalysisError(f"run {k}: {err.message}", hint=err.hint) from None
    ref = dts[0]
    odd = [k for k, d in enumerate(dts) if abs(d - ref) > UNIFORM_RTOL * ref]
    if odd:
        rates = ", ".join(f"run {k}: {1.0 / dts[k]:.6g} Hz" for k in [0] + odd[:5])
        raise AnalysisError(
            f"runs have different sample rates ({rates}); one frequency grid for all runs "
            "and their simulations needs one sample rate",
            hint="resample every run (and simulate on the same grid) with one sample time, "
            "e.g. options.sample_time: 0.01 s")
    n = max(np.asarray(t).size for t in ts)
    if duration is not None:
        nd = int(round(float(duration) / ref))
        if nd < n:
            raise AnalysisError(
                f"duration {duration:g} s ({nd} samples) is shorter than the longest run "
                f"({n} samples, {n * ref:g} s)", hint="increase the padded duration")
        n = nd
    return n, ref


# --------------------------------------------------------------------------- FFT ratio

def _window_values(window, t, u) -> np.ndarray:
    if window is None:
        return np.ones(t.size)
    if isinstance(window, str):
        if window == "sweep":
            return sweep_window(t, u=u)
        raise AnalysisError(f"unknown window {window!r}",
                            hint="use None (rectangular), 'sweep', an array or a callable")
    if callable(window):
        window = window(t, u)
    w = np.asarray(window, dtype=float)
    if w.shape != t.shape or not np.all(np.isfinite(w)):
        raise AnalysisError(f"window must be a finite array of the run's length {t.size}, got "
                            f"shape {w.shape}", hint="build it with sweep_window(t, span)")
    return w


def transfer_function(t, u, y, n_fft: int | None = None, window=None):
    """Complex transfer function ``H = Y / U`` of one run (seed eq. 4.5): FFT of the windowed,
    zero-padded input and output. Returns ``(f, H)`` with ``f = k / (n_fft dt)`` in Hz,
    ``k = 0 .. n_fft // 2``; H is NaN where U is exactly 0.

    ``window``: None (rectangular), ``"sweep"`` (`sweep_window` from the run's own span), an
    array of the run's length, or a callable ``(t, u) -> array``; the same window multiplies
    input and output. ``n_fft`` defaults to the run's length. Several outputs of one run:
    `InputSpectra` (U computed once).
    """
    return InputSpectra(t, u, n_fft=n_fft, window=window).transfer(y)


def transfer_functions(runs: Sequence, n_fft: int | None = None, window=None,
                       duration: float | None = None):
    """`transfer_function` of several runs ``[(t, u, y), ...]`` on one frequency grid.

    All runs are padded to one length (`common_length`: the longest run, or ``duration``, or
    ``n_fft``), so they share the resolution ``1 / (n_fft dt)``; different sample rates are an
    AnalysisError. Pass the measured runs and their simulations together (or the same
    ``n_fft``) so both land on the same grid. Returns ``(f, Hs)`` with one row per run.
    """
    runs = list(runs)
    n, _ = common_length([r[0] for r in runs], duration)
    if n_fft is not None:
        if int(n_fft) < n:
            raise AnalysisError(f"n_fft={n_fft} is shorter than the longest run ({n} samples)",
                                hint="leave n_fft=None to pad to the longest run")
        n = int(n_fft)
    rows, f = [], None
    for k, (t, u, y) in enumerate(runs):
        try:
            f, H = transfer_function(t, u, y, n, window)
        except AnalysisError as err:
            raise AnalysisError(f"run {k}: {err.message}", hint=err.hint) from None
        rows.append(H)
    return f, np.vstack(rows)


# --------------------------------------------------------------------------- averaging, CIs

def unwrapped_phase(H) -> np.ndarray:
    """Phase of ``H`` in deg, unwrapped along the last axis (frequency) over the finite bins;
    the first finite bin lies in (-180, 180]. NaN where H is NaN."""
    H = np.asarray(H, dtype=complex)
    if H.ndim == 1 and H.size and np.isfinite(H).all():  # one curve, every bin finite
        return np.degrees(np.unwrap(np.angle(H)))
    out = np.full(H.shape, np.nan)
    flat_h, flat_o = H.reshape(-1, H.shape[-1]), out.reshape(-1, H.shape[-1])
    for row_h, row_o in zip(flat_h, flat_o, strict=True):
        ok = np.isfinite(row_h)
        row_o[ok] = np.degrees(np.unwrap(np.angle(row_h[ok])))
    return out


def _as_runs(Hs, need: int = 1) -> np.ndarray:
    try:
        H = np.asarray(Hs, dtype=complex)
    except ValueError:
        raise AnalysisError("transfer functions of different lengths cannot be averaged",
                            hint="compute them with transfer_functions() on one grid") from None
    if H.ndim != 2:
        raise AnalysisError(f"expected one transfer function per row (runs x frequencies), got "
                            f"shape {H.shape}", hint="stack the runs with np.vstack")
    if H.shape[0] < need:
        raise AnalysisError(f"an interval needs at least {need} runs, got {H.shape[0]}",
                            hint="add runs, or only average them (average_transfer)")
    return H


def average_transfer(Hs) -> np.ndarray:
    """Mean complex transfer function over runs (rows): the average of the real parts and of
    the imaginary parts (seed 4.4.2, before eq. 4.6)."""
    H = _as_runs(Hs)
    return H.real.mean(axis=0) + 1j * H.imag.mean(axis=0)


def gain_phase_intervals(Hs, confidence: float = 0.95, small_angle_limit: float = 30.0):
    """Mean gain and phase over runs and their confidence intervals (seed eq. 4.6-4.9).

    Returns ``(gain_mean, gain_lo, gain_hi, phase_mean, phase_lo, phase_hi)``, phases in deg.
    The half widths of the real and imaginary parts are the two-sided Student-t ones,
    ``h = t.ppf((1 + confidence) / 2, n - 1) s / sqrt(n)`` (eq. 4.2 in place of sigma, as the
    seed says), combined as ``h_gain = sqrt(h_re^2 + h_im^2)`` (eq. 4.8) and
    ``h_phase = arcsin(h_gain / gain_mean)`` (eq. 4.9). ``gain_lo`` is clipped at 0.

    Eq. 4.9 is the tangent angle of a disc of radius ``h_gain`` around the mean, a good picture
    only while the disc is small. Where ``h_phase`` would exceed ``small_angle_limit`` deg (or
    the disc contains 0), the phase half width is instead the Student-t half width of the run
    phases themselves, unwrapped relative to the mean phase (deviations measured from it),
    capped at 180 deg (the sine sweep in docs/maneuvers.md).
    """
    if not 0.0 < confidence < 1.0:
        raise AnalysisError(f"confidence must lie strictly between 0 and 1, got {confidence!r}",
                            hint="use e.g. 0.95 for a 95 % interval")
    if not 0.0 < small_angle_limit <= 90.0:
        raise AnalysisError(f"small_angle_limit must be in (0, 90] deg, got {small_angle_limit!r}",
                            hint="e.g. 30 deg")
    H = _as_runs(Hs, need=2)
    n = H.shape[0]
    coef = t_quantile(0.5 * (1.0 + confidence), n - 1) / math.sqrt(n)
    mean = average_transfer(H)
    h_gain = coef * np.hypot(H.real.std(axis=0, ddof=1), H.imag.std(axis=0, ddof=1))
    gain = np.abs(mean)
    phase = unwrapped_phase(np.where(gain > 0, mean, np.nan))  # no phase of a zero mean
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = h_gain / gain
        small = ratio <= math.sin(math.radians(small_angle_limit))
        half = np.degrees(np.arcsin(np.where(small, ratio, 0.0)))
        dev = np.degrees(np.angle(H * np.conj(mean)))  # run phase minus mean phase, wrapped
        spread = coef * np.sqrt(np.sum(dev**2, axis=0) / (n - 1))
    half = np.where(small, half, np.minimum(spread, 180.0))
    half = np.where(np.isfinite(gain), half, np.nan)
    return (gain, np.maximum(gain - h_gain, 0.0), gain + h_gain,
            phase, phase - half, phase + half)


# --------------------------------------------------------------------------- Welch: H1, coherence

@functools.lru_cache(maxsize=16)
def _segment_window(window, nperseg: int) -> tuple[np.ndarray, float]:
    """``scipy.signal.get_window(window, nperseg)`` (DFT-even, as csd takes it) and its power
    ``sum(w^2)``, summed as scipy's ShortTimeFFT does (for its density scaling)."""
    from scipy.signal import get_window

    w = get_window(window, nperseg)
    w.setflags(write=False)
    return w, sum(w.real**2 + w.imag**2)


class InputSpectra:
    """One run's input ``u`` with its spectra computed once for all the run's outputs ``y``:

    * the FFT of the windowed, zero-padded input for ``H = Y / U`` (`transfer`, seed eq. 4.5;
      ``n_fft`` and ``window`` as in `transfer_function`);
    * the windowed Welch segment FFTs of the input and its density Pxx, from which every output's
      Pyy and Pxy follow (`spectra`; `h1`, `coherence` as `h1_estimate`, `coherence`, seed eq.
      4.4; ``nperseg``, ``overlap`` and ``segment_window`` as their ``nperseg``, ``overlap`` and
      ``window``).

    The Welch arithmetic is scipy.signal.csd's (scipy >= 1.15, ShortTimeFFT): the window scaled
    to a one-sided density (``1 / sqrt(fs sum(w^2))``), segments of ``nperseg`` samples every
    ``nperseg - int(overlap nperseg)`` from the first sample, no detrending (as MATLAB), the
    per-segment products ``conj(X) Y`` doubled except at 0 Hz and Nyquist, then their mean over
    the segments; tests/test_spectral.py compares it with csd and scipy.signal.coherence. Each
    part is formed for the first output that needs it, after that output is checked (so errors
    come in the order of the one-run functions).
    """

    def __init__(self, t, u, *, n_fft: int | None = None, window=None, nperseg: int | None = None,
                 overlap: float = 0.5, segment_window="hann"):
        self.t, self.u = check_record(t, u, name="u")
        self.n = self.t.size if n_fft is None else int(n_fft)
        self._window = window
        self._settings = (nperseg, overlap, segment_window)
        self._fft: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # f, window, U
        self._U: np.ndarray | None = None  # the input's segment FFTs

    def transfer(self, y) -> tuple[np.ndarray, np.ndarray]:
        """``(f, H)`` of the output ``y`` (sampled on the run's t): ``H = Y / U`` on
        ``f = k / (n_fft dt)``, NaN where U is exactly 0."""
        t = self.t
        y = check_signal(t, y)
        if self._fft is None:
            w = _window_values(self._window, t, self.u)
            U = np.fft.rfft(zero_pad(self.u * w, self.n))
            self._fft = (np.fft.rfftfreq(self.n, float((t[-1] - t[0]) / (t.size - 1))), w, U)
        f, w, U = self._fft
        Y = np.fft.rfft(y * w, self.n)  # zero-padded to n (U's zero_pad checked n >= t.size)
        with np.errstate(divide="ignore", invalid="ignore"):
            H = Y / U
        H[U == 0] = np.nan
        return f, H

    def _input(self) -> np.ndarray:
        if self._U is not None:
            return self._U
        t = self.t
        nperseg, overlap, window = self._settings
        fs = (t.size - 1) / (t[-1] - t[0])
        if nperseg is None:
            nperseg = int(t.size // 4.5)  # MATLAB: 8 segments at 50 % overlap
        nperseg = int(nperseg)
        if not 8 <= nperseg <= t.size:
            raise AnalysisError(f"nperseg must be between 8 and the run's {t.size} samples, got "
                                f"{nperseg}", hint="e.g. nperseg = 2048 (20.48 s at 100 Hz)")
        if not 0.0 <= overlap < 1.0:
            raise AnalysisError(f"overlap must be a fraction in [0, 1), got {overlap!r}",
                                hint="e.g. overlap=0.5 (50 %)")
        from scipy import fft

        noverlap = int(overlap * nperseg)
        self.nperseg, self.hop = nperseg, nperseg - noverlap
        self.count = (t.size - noverlap) // self.hop  # whole segments only
        w, power = _segment_window(window, nperseg)
        self.win = w * (1 / np.sqrt(power / (1 / fs)))
        self.f = fft.rfftfreq(nperseg, 1 / fs)
        self._U = self._segments(self.u)
        self.pxx = self._density(self._U)
        return self._U

    def _segments(self, x: np.ndarray) -> np.ndarray:
        """Windowed segment FFTs of ``x``, bins x segments (the layout csd averages over)."""
        from scipy import fft

        x = np.ascontiguousarray(x)
        step = x.strides[0]
        seg = np.lib.stride_tricks.as_strided(x, (self.count, self.nperseg), (self.hop * step, step),
                                              writeable=False)
        return np.ascontiguousarray(fft.rfft(seg * self.win, axis=-1).T)

    def _density(self, X: np.ndarray, Y: np.ndarray | None = None) -> np.ndarray:
        """Mean over segments of ``|X|^2`` (Y None) or ``conj(X) Y``, one-sided (doubled)."""
        P = X.real**2 + X.imag**2 if Y is None else Y * X.conj()
        P[1:-1 if self.nperseg % 2 == 0 else None] *= 2
        return P.mean(axis=-1)

    def spectra(self, y) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(f, Pxx, Pyy, Pxy)`` of the output ``y`` (sampled on the run's t): Welch densities
        in signal unit^2 / Hz, Pxy complex."""
        y = check_signal(self.t, y)
        U = self._input()
        Y = self._segments(y)
        return self.f, self.pxx, self._density(Y), self._density(U, Y)

    def h1(self, y) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`h1_estimate` of the output ``y``: ``(f, H1, coherence)``."""
        f, pxx, pyy, pxy = self.spectra(y)
        with np.errstate(divide="ignore", invalid="ignore"):
            h1 = np.where(pxx > 0, pxy / np.where(pxx > 0, pxx, 1.0), np.nan)
            coh = np.abs(pxy) ** 2 / (pxx * pyy)
        return f, h1, coh

    def coherence(self, y) -> tuple[np.ndarray, np.ndarray]:
        """`coherence` of the output ``y``: ``(f, C)``."""
        f, pxx, pyy, pxy = self.spectra(y)
        with np.errstate(divide="ignore", invalid="ignore"):
            return f, np.abs(pxy) ** 2 / (pxx * pyy)


def h1_estimate(t, u, y, nperseg: int | None = None, overlap: float = 0.5,
                window: str = "hann"):
    """H1 estimate ``Pxy / Pxx`` over Welch segments of one long run (ISO 7401 random steer).

    Returns ``(f, H1, coherence)``; coherence as in `coherence`. ``nperseg`` defaults to
    MATLAB's 8 segments at 50 % overlap; the resolution is ``fs / nperseg``. NaN where Pxx is 0.
    Several outputs of one run: `InputSpectra` (the input's spectrum computed once).
    """
    return InputSpectra(t, u, nperseg=nperseg, overlap=overlap, segment_window=window).h1(y)


def coherence(t, u, y, nperseg: int | None = None, overlap: float = 0.5, window: str = "hann"):
    """Magnitude-squared coherence ``|Gxy|^2 / (Gxx Gyy)`` (seed eq. 4.4), Welch-averaged as
    MATLAB ``mscohere``; equal to ``scipy.signal.coherence`` with the same window, segments and
    ``detrend=False``. MATLAB's default window is Hamming: pass ``window="hamming"`` for it.
    Returns ``(f, C)``; NaN where an auto spectrum is 0. Several outputs: `InputSpectra`."""
    return InputSpectra(t, u, nperseg=nperseg, overlap=overlap, segment_window=window).coherence(y)


def grid_step(f) -> float:
    """The bin width of a uniform frequency grid (its largest step), 0 for None or fewer than 2
    bins: the resolution a band edge found on that grid is quantised to."""
    if f is None:
        return 0.0
    f = np.asarray(f, dtype=float)
    if f.ndim != 1 or f.size < 2:
        return 0.0
    return float(np.max(np.diff(f)))


def _bands(f: np.ndarray, ok: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [a, b] (inclusive) of the runs of True in ``ok``."""
    edges = np.diff(np.concatenate([[0], ok.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1, strict=True))


def usable_band(f, coherence, threshold: float = 0.9,
                f_range: tuple[float, float] | None = None) -> tuple[float, float]:
    """Band where the coherence stays at or above ``threshold`` (seed 4.4.3: 0.9).

    The coherent bands are the contiguous runs of bins ``f > 0`` with coherence >= threshold.
    Without ``f_range`` the widest of them is returned; with ``f_range = (lo, hi)`` (the
    declared frequencies, e.g. the active steering 0.2-2 Hz) the one overlapping it most, clipped
    to it. Returns the lowest and highest coherent bin ``(f_lo, f_hi)``. AnalysisError when the
    coherence is below the threshold everywhere, or when ``f_range`` lies outside every
    coherent band (the message names the excited bands).
    """
    f = np.asarray(f, dtype=float)
    c = np.asarray(coherence, dtype=float)
    if f.ndim != 1 or c.shape != f.shape:
        raise AnalysisError(f"f and coherence must be 1-D arrays of the same length, got shapes "
                            f"{f.shape} and {c.shape}", hint="pass the output of coherence()")
    if not 0.0 < threshold <= 1.0:
        raise AnalysisError(f"threshold must be in (0, 1], got {threshold!r}",
                            hint="the seed uses 0.9")
    ok = (f > 0) & (c >= threshold)  # NaN compares False
    bands = _bands(f, ok)
    if not bands:
        pos = (f > 0) & np.isfinite(c)
        peak = (f"; its maximum is {np.max(c[pos]):.3g} at {f[pos][np.argmax(c[pos])]:.3g} Hz"
                if pos.any() else "")
        raise AnalysisError(
            f"the coherence stays below {threshold:g} at every frequency{peak}: the output is "
            "not explained by the input anywhere (noise, non-linearity, or no excitation)",
            hint="check that input and output belong to the same run and are synchronised, that "
            "the steering excites the vehicle, and the sensor noise; or lower the threshold")
    desc = ", ".join(f"{f[a]:.3g}-{f[b]:.3g} Hz" for a, b in bands[:5])
    if len(bands) > 5:
        desc += f", ... {len(bands) - 5} more"
    if f_range is None:
        a, b = max(bands, key=lambda ab: (f[ab[1]] - f[ab[0]], -ab[0]))
        return float(f[a]), float(f[b])
    lo, hi = (float(v) for v in f_range)
    if not lo < hi:
        raise AnalysisError(f"f_range must be (low, high) with low < high, got {f_range!r}",
                            hint="e.g. f_range=(0.2, 2.0) Hz")
    best, best_overlap = None, -1.0
    declared = (f >= lo) & (f <= hi)
    for a, b in bands:
        sel = a + np.flatnonzero(declared[a:b + 1])
        if sel.size:
            width = f[sel[-1]] - f[sel[0]]
            if width > best_overlap:
                best, best_overlap = sel, width
    if best is None:
        raise AnalysisError(
            f"the declared frequency range {lo:g}-{hi:g} Hz lies outside the excited band "
            f"(coherence >= {threshold:g}: {desc})",
            hint="declare a range inside the excited band, or check that the sweep covers the "
            "declared frequencies")
    return float(f[best[0]]), float(f[best[-1]])
