"""ISO 7401 frequency-response characteristic values and the validity limit (seed 4.4.2,
"Validity Criteria"; 4.4.3 "Discussion of the Results").

Convention: ``f(f, H, **options) -> float`` on a frequency grid ``f`` (Hz, increasing) and the
complex transfer function ``H`` on it (output unit per input unit), e.g. the averaged
``average_transfer(Hs)``. Pass only the usable band (``usable_band``): bins outside it are noise
for a measurement. Gains are ``|H|``; phases are in deg, unwrapped along f (`unwrapped_phase`),
negative for a lag. A value that does not exist (no peak, the gain never falls 3 dB, the phase
never reaches the level, the frequency lies outside the grid) is NaN.

Crossings are interpolated linearly between the two bracketing bins; the peak is the vertex of
the parabola through the three bins around the discrete maximum.
"""

from __future__ import annotations

import math

import numpy as np

from vdspec.errors import AnalysisError
from vdspec.metrics import MetricDef, metric_def
from vdspec.signals.spectral import unwrapped_phase

__all__ = [
    "FREQUENCY_METRICS",
    "bandwidth_3db",
    "equivalent_time_lag",
    "frequency_at_phase",
    "peak_frequency",
    "peak_to_steady_ratio",
    "phase_at",
    "steady_state_gain",
    "validity_limit",
]

_NAN = float("nan")
#: Default upper end of the low band of `steady_state_gain` (Hz).
STEADY_BAND_MAX = 0.1


def _check(f, H) -> tuple[np.ndarray, np.ndarray]:
    f = np.asarray(f, dtype=float)
    H = np.asarray(H, dtype=complex)
    if f.ndim != 1 or H.shape != f.shape:
        raise AnalysisError(f"f and H must be 1-D arrays of the same length, got shapes "
                            f"{f.shape} and {H.shape}",
                            hint="pass the frequency grid and one transfer function on it")
    if f.size < 2:
        raise AnalysisError(f"a frequency response needs at least 2 frequencies, got {f.size}",
                            hint="check the usable band: it holds fewer than 2 bins")
    if not (np.isfinite(f).all() and np.isfinite(H).all()):
        bad = int(np.count_nonzero(~np.isfinite(f))) + int(np.count_nonzero(~np.isfinite(H)))
        raise AnalysisError(
            f"f and H must be finite, but {bad} value(s) are NaN/inf",
            hint="restrict f and H to the usable band (where the input spectrum is not zero): "
            "sel = (f >= f_lo) & (f <= f_hi)")
    if (f[1:] <= f[:-1]).any():
        raise AnalysisError("f must be strictly increasing",
                            hint="pass the frequency grid of transfer_functions()")
    return f, H


def _steady(f: np.ndarray, g: np.ndarray, band) -> float:
    if band is None:
        sel = (f > 0) & (f <= STEADY_BAND_MAX)
        if not sel.any():
            pos = np.flatnonzero(f > 0)
            if pos.size == 0:
                return _NAN
            sel = np.zeros(f.size, bool)
            sel[pos[0]] = True
    else:
        lo, hi = (float(v) for v in band)
        sel = (f >= lo) & (f <= hi)
        if not sel.any():
            raise AnalysisError(
                f"the steady-state band {lo:g}-{hi:g} Hz holds no frequency of the grid "
                f"({f[0]:.4g}-{f[-1]:.4g} Hz, step {f[1] - f[0]:.4g} Hz)",
                hint="widen the band or leave it unset (lowest resolved frequencies)")
    return float(np.mean(g[sel]))


def steady_state_gain(f, H, band: tuple[float, float] | None = None) -> float:
    """Low-frequency gain: mean ``|H|`` over ``band`` (Hz). Default: the bins ``0 < f <= 0.1
    Hz``, or, when ``f`` starts above 0.1 Hz (restricted to the excited band, e.g. a sweep from
    0.2 Hz), its lowest bin (ISO 7401 steady-state gain; seed 4.4.2 "steady state gain")."""
    f, H = _check(f, H)
    return _steady(f, np.abs(H), band)


def _peak(f, H, band, hysteresis) -> tuple[float, float]:
    """(frequency, gain) of the parabola-refined maximum of |H|; NaN if the maximum is at an end
    of the grid or below (1 + hysteresis) times the steady-state gain."""
    f, H = _check(f, H)
    g = np.abs(H)
    k = int(np.argmax(g))
    gss = _steady(f, g, band)
    if k == 0 or k == g.size - 1 or not g[k] >= (1.0 + hysteresis) * gss:
        return _NAN, _NAN
    a, b, c = g[k - 1], g[k], g[k + 1]
    h1, h2 = f[k] - f[k - 1], f[k + 1] - f[k]
    curv = ((a - b) * h2 + (c - b) * h1) / (h1 * h2 * (h1 + h2))
    if curv >= 0:
        return float(f[k]), float(b)
    slope = ((c - b) - curv * h2 * h2) / h2
    x = min(max(-slope / (2.0 * curv), -h1), h2)
    return float(f[k] + x), float(b + slope * x + curv * x * x)


def peak_frequency(f, H, band: tuple[float, float] | None = None,
                   hysteresis: float = 0.01) -> float:
    """Frequency of the gain peak (seed 4.4.2 "peak response frequency"), parabola-refined; NaN
    without a peak: the maximum of ``|H|`` lies at an end of ``f`` or is less than
    ``1 + hysteresis`` times the steady-state gain (over ``band``)."""
    return _peak(f, H, band, hysteresis)[0]


def peak_to_steady_ratio(f, H, band: tuple[float, float] | None = None,
                         hysteresis: float = 0.01) -> float:
    """Peak gain / steady-state gain (seed 4.4.2 "peak amplitude ratio ... if there is a
    peak"); NaN without a peak (see `peak_frequency`)."""
    fp, gp = _peak(f, H, band, hysteresis)
    if math.isnan(fp):
        return _NAN
    f, H = _check(f, H)
    return gp / _steady(f, np.abs(H), band)


def _first_crossing(f: np.ndarray, v: np.ndarray, level: float) -> float:
    """First f where v reaches ``level`` from the side v[0] lies on; linear interpolation."""
    d = v - level
    if d[0] == 0:
        return float(f[0])
    hit = np.flatnonzero(np.sign(d[1:]) != np.sign(d[0]))
    if hit.size == 0:
        return _NAN
    k = int(hit[0]) + 1
    return float(f[k - 1] + (f[k] - f[k - 1]) * d[k - 1] / (d[k - 1] - d[k]))


def bandwidth_3db(f, H, band: tuple[float, float] | None = None) -> float:
    """First frequency where ``|H|`` falls 3 dB below the steady-state gain, i.e. to
    ``10**(-3/20) = 0.708`` times it (seed 4.4.2 "bandwidth"), searched from the lowest
    frequency (after a peak, if any); NaN if it never falls that far or starts below."""
    f, H = _check(f, H)
    g = np.abs(H)
    level = 10.0 ** (-3.0 / 20.0) * _steady(f, g, band)
    if not g[0] > level:
        return _NAN
    return _first_crossing(f, g, level)


def phase_at(f, H, f0: float = 1.0) -> float:
    """Phase in deg at ``f0`` Hz (default 1 Hz), linearly interpolated between bins of the
    unwrapped phase; NaN if ``f0`` lies outside ``f``."""
    f, H = _check(f, H)
    if not f[0] <= f0 <= f[-1]:
        return _NAN
    return float(np.interp(f0, f, unwrapped_phase(H)))


def frequency_at_phase(f, H, phase: float = -45.0) -> float:
    """First frequency where the unwrapped phase reaches ``phase`` deg (e.g. -45, -90: a lag;
    seed 4.4.2 "the frequency at which the phase angle reaches 90 degrees"), interpolated;
    NaN if it never does within ``f``."""
    f, H = _check(f, H)
    return _first_crossing(f, unwrapped_phase(H), float(phase))


def equivalent_time_lag(f, H, f0: float = 1.0) -> float:
    """Equivalent time lag in s, ``-phase_at(f0) / (360 deg * f0)`` (ISO 7401 style: the phase
    lag at 1 Hz as a time; positive for a lagging output); NaN if ``f0`` is outside ``f``."""
    if not f0 > 0:
        raise AnalysisError(f"f0 must be a positive frequency in Hz, got {f0!r}",
                            hint="ISO 7401 uses 1 Hz")
    return -phase_at(f, H, f0) / (360.0 * f0)


def validity_limit(f, sim, lower, upper, f_range: tuple[float, float]) -> float:
    """Validity limit (seed 4.4.3): the highest frequency up to which the simulated curve
    ``sim`` stays inside ``[lower, upper]`` continuously from the start of ``f_range``.

    Only grid frequencies inside ``f_range`` are judged. Returns NaN if the curve is outside at
    the first of them; ``f_range[1]`` if it is inside at all of them; otherwise the frequency
    where it leaves the band, interpolated linearly between the last bin inside and the first
    outside (the margin ``min(sim - lower, upper - sim)`` crossing 0). NaN in any of the curves
    counts as outside. Gains, phases (deg, unwrapped alike) or any other curve on ``f``.
    """
    f = np.asarray(f, dtype=float)
    curves = [np.asarray(v, dtype=float) for v in (sim, lower, upper)]
    if f.ndim != 1 or any(c.shape != f.shape for c in curves):
        raise AnalysisError(
            "f, sim, lower and upper must be 1-D arrays of the same length, got shapes "
            f"{f.shape}, " + ", ".join(str(c.shape) for c in curves),
            hint="evaluate simulation and bounds on the same frequency grid")
    lo, hi = (float(v) for v in f_range)
    if not lo < hi:
        raise AnalysisError(f"f_range must be (low, high) with low < high, got {f_range!r}",
                            hint="e.g. the usable band (0.2, 2.0) Hz")
    sel = np.flatnonzero((f >= lo) & (f <= hi))
    if sel.size == 0:
        raise AnalysisError(f"f_range {lo:g}-{hi:g} Hz holds no frequency of the grid "
                            f"({f.min():.4g}-{f.max():.4g} Hz)",
                            hint="pass a range inside the frequency grid")
    s, a, b = (c[sel] for c in curves)
    with np.errstate(invalid="ignore"):
        margin = np.minimum(s - a, b - s)
    inside = margin >= 0  # NaN -> False
    if not inside[0]:
        return _NAN
    out = np.flatnonzero(~inside)
    if out.size == 0:
        return hi
    k = int(out[0])
    fk = f[sel]
    m0, m1 = margin[k - 1], margin[k]
    if not np.isfinite(m1):
        return float(fk[k - 1])
    return float(fk[k - 1] + (fk[k] - fk[k - 1]) * m0 / (m0 - m1))


def _def(name, func, unit, title, options=None) -> MetricDef:
    return metric_def(name, func, unit, title, options, kind="frequency")


#: Frequency-response metrics, called as ``func(f, H, **options)`` (``kind="frequency"``).
#: Units: ``"gain"`` output per input, ``"Hz"``, ``"1"``, ``"deg"``, ``"s"``.
FREQUENCY_METRICS: dict[str, MetricDef] = {
    m.name: m
    for m in (
        _def("steady_state_gain", steady_state_gain, "gain", "Steady-state gain"),
        _def("peak_frequency", peak_frequency, "Hz", "Peak response frequency",
             {"hysteresis": 0.01}),
        _def("peak_to_steady_ratio", peak_to_steady_ratio, "1", "Peak-to-steady-state ratio",
             {"hysteresis": 0.01}),
        _def("bandwidth_3db", bandwidth_3db, "Hz", "Bandwidth (-3 dB)"),
        _def("phase_at", phase_at, "deg", "Phase at 1 Hz", {"f0": 1.0}),
        _def("frequency_at_phase_45", frequency_at_phase, "Hz", "Frequency at -45 deg phase",
             {"phase": -45.0}),
        _def("frequency_at_phase_90", frequency_at_phase, "Hz", "Frequency at -90 deg phase",
             {"phase": -90.0}),
        _def("equivalent_time_lag", equivalent_time_lag, "s", "Equivalent time lag at 1 Hz",
             {"f0": 1.0}),
    )
}


def _curve(*_args, **_kw) -> float:
    raise TypeError("a curve criterion is judged by the pipeline over frequency, not called")


#: Curve criteria of the frequency-response maneuvers (compare ``band``): the averaged
#: simulation's gain or phase over frequency must stay inside the experimental interval plus
#: allowance over the declared range (the EDZ analogue in frequency, seed 4.4.3).
CURVE_METRICS: dict[str, MetricDef] = {
    "gain": MetricDef(name="gain", func=_curve, unit="gain",
                      title="Gain of the transfer function over frequency", kind="curve"),
    "phase": MetricDef(name="phase", func=_curve, unit="deg",
                       title="Phase of the transfer function over frequency", kind="curve"),
}
