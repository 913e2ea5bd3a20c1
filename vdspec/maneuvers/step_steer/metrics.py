"""ISO 7401 step-steer characteristic values (seed 4.3.1, fig. 4.4/4.5).

Convention: ``f(t, y, y0, yss, **options) -> float``. ``t`` is time relative to the reference
time (0 at the 50 % steering point; arrays may start before 0), ``y`` the output, ``y0`` and
``yss`` its initial and final steady values. Every metric works on the normalised response
``z = (y - y0) / (yss - y0)`` (0 before, 1 after the step), so steps in either direction give the
same times and ratios. A value that does not exist (never settles, level never reached, a
peak at the record's edge) is NaN; so is every metric when ``yss == y0`` (the output does not
respond). An aperiodic response (no overshoot) has overshoot ratio 1 and peak value ``yss``
(its maximum is its steady value) and no peak time (NaN; seed 4.3.1): see `overshoot_ratio`.

Level crossings are linearly interpolated between the bracketing samples (time error
<= dt**2 * max|z''| / (8 |z'|)); the peak is refined with a parabola through the three samples
around the discrete maximum (time error ~ dt**2 |z'''| / (6 |z''|), value error
<= dt**3 |z'''| / 16, leading order).
"""

from __future__ import annotations

import math

import numpy as np

from vdspec.errors import AnalysisError
from vdspec.metrics import MetricDef, by_name, metric_def

__all__ = [
    "aperiodic",
    "delay_time",
    "overshoot_ratio",
    "peak_time",
    "peak_value",
    "response_time",
    "rise_time",
    "settling_time",
    "steady_state_gain",
]

_NAN = float("nan")


def steady_state_gain(y0: float, yss: float, u0: float, uss: float) -> float:
    """Steady-state gain ``(yss - y0) / (uss - u0)`` (seed 4.3.1, tables 4.3/4.4; ISO 7401),
    e.g. yaw rate per steering-wheel angle in 1/s."""
    vals = (y0, yss, u0, uss)
    if not all(math.isfinite(float(v)) for v in vals):
        raise AnalysisError(f"steady_state_gain needs finite levels, got y0={y0!r}, yss={yss!r}, "
                            f"u0={u0!r}, uss={uss!r}", hint="compute the levels with vdspec.signals")
    if uss == u0:
        raise AnalysisError(
            f"steady_state_gain: the input does not change (u0 = uss = {u0!r}), so the gain is "
            "undefined", hint="use the 0 % and 100 % levels that step_levels() found")
    return float((yss - y0) / (uss - u0))


def _normalise(t, y, y0, yss) -> tuple[np.ndarray, np.ndarray] | None:
    """Checked ``t`` and ``z = (y - y0)/(yss - y0)``; None when ``yss == y0``."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.shape != t.shape:
        raise AnalysisError(
            f"t and y must be 1-D arrays of the same length, got shapes {t.shape} and {y.shape}",
            hint="pass the aligned time grid and the output sampled on it")
    if t.size < 3:
        raise AnalysisError(f"a step response needs at least 3 samples, got {t.size}",
                            hint="check the alignment grid")
    bad_y, bad_t = int(np.count_nonzero(~np.isfinite(y))), int(np.count_nonzero(~np.isfinite(t)))
    if bad_y or bad_t:
        raise AnalysisError(
            f"t and y must be finite, but t has {bad_t} and y has {bad_y} NaN/inf value(s)",
            hint="align the runs on common_grid() so that every grid point is covered, or drop "
            "the NaN samples")
    if np.any(np.diff(t) <= 0):
        raise AnalysisError("t must be strictly increasing", hint="pass the aligned time grid")
    if not (math.isfinite(float(y0)) and math.isfinite(float(yss))):
        raise AnalysisError(f"y0 and yss must be finite, got y0={y0!r}, yss={yss!r}",
                            hint="compute them with steady_value_before/after()")
    if yss == y0:
        return None
    return t, (y - y0) / (yss - y0)


def _check_level(name: str, value: float, upper: float | None = None) -> float:
    value = float(value)
    if not math.isfinite(value) or value <= 0 or (upper is not None and value > upper):
        limit = f" and at most {upper:g}" if upper is not None else ""
        raise AnalysisError(f"{name} must be a fraction of the step greater than 0{limit}, "
                            f"got {value!r}", hint=f"e.g. {name}=0.9 for 90 %")
    return value


def _interp(t: np.ndarray, z: np.ndarray, j: int, level: float) -> float:
    """Time where the segment j -> j+1 crosses ``level`` (linear interpolation)."""
    z0, z1 = z[j], z[j + 1]
    if z1 == z0:
        return float(t[j + 1])
    return float(t[j] + (t[j + 1] - t[j]) * (level - z0) / (z1 - z0))


def _first_reach(z: np.ndarray, level: float) -> int | None:
    """Index of the first sample with z >= level, or None (never reached / reached at start)."""
    hits = np.flatnonzero(z >= level)
    if hits.size == 0 or hits[0] == 0:
        return None  # never reached, or already reached before the record: crossing unknown
    return int(hits[0])


def _crossing(t: np.ndarray, z: np.ndarray, level: float) -> float:
    k = _first_reach(z, level)
    return _NAN if k is None else _interp(t, z, k - 1, level)


def response_time(t, y, y0: float, yss: float, level: float = 0.9) -> float:
    """ISO 7401 response time: first time z reaches ``level`` (default 90 %), relative to the
    reference time, interpolated between samples; NaN if never reached (seed 4.3.1)."""
    level = _check_level("level", level)
    tz = _normalise(t, y, y0, yss)
    return _NAN if tz is None else _crossing(*tz, level)


def delay_time(t, y, y0: float, yss: float, level: float = 0.5) -> float:
    """Delay time t_d: first time z reaches ``level`` (default 50 %), relative to the reference
    time (seed 4.3.1, fig. 4.4); NaN if never reached."""
    level = _check_level("level", level)
    tz = _normalise(t, y, y0, yss)
    return _NAN if tz is None else _crossing(*tz, level)


def rise_time(t, y, y0: float, yss: float, low: float = 0.1, high: float = 0.9) -> float:
    """Rise time t_r from ``low`` to ``high`` (seed 4.3.1: 10-90 %, 5-95 %, 0-100 %).

    ``high`` is its first crossing; ``low`` is the last upward crossing of ``low`` before it
    (the start of the rise that reaches ``high``; the same as the first crossing unless noise
    before the step pokes above ``low``). ``low=0`` is allowed (last time z <= 0). NaN if
    either is not found in the record.
    """
    low = _check_level("low", low) if low != 0 else 0.0
    high = _check_level("high", high)
    if not low < high:
        raise AnalysisError(f"rise_time needs low < high, got low={low!r}, high={high!r}",
                            hint="e.g. low=0.1, high=0.9")
    tz = _normalise(t, y, y0, yss)
    if tz is None:
        return _NAN
    t, z = tz
    k = _first_reach(z, high)
    if k is None:
        return _NAN
    below = np.flatnonzero(z[:k] <= low)
    if below.size == 0:
        return _NAN
    j = int(below[-1])
    return _interp(t, z, k - 1, high) - _interp(t, z, j, low)


def _peak(t, y, y0, yss, hysteresis: float = 0.01, until: float = math.inf) -> tuple[float, float]:
    """(time, z) of the first maximum: the largest z of the first lobe above 1, parabola-refined.

    The lobe runs from the first exceedance of 1 to the first return below 1 - hysteresis; it
    must start no later than ``until``. An aperiodic response (no such lobe, or one whose
    maximum stays below 1 + hysteresis) gives ``(NaN, 1.0)``: no peak time, the maximum is the
    steady value (`overshoot_ratio`). ``(NaN, NaN)``: no response (``yss == y0``), a maximum at
    the record's edge (not observed), or a response that never comes within ``hysteresis`` of
    its steady value (the record ends before it gets there)."""
    tz = _normalise(t, y, y0, yss)
    if tz is None:
        return _NAN, _NAN
    t, z = tz
    above = np.flatnonzero((z > 1.0) & (t <= until))
    if above.size == 0:
        if not np.any(z >= 1.0 - hysteresis):
            return _NAN, _NAN  # never comes to its steady value: neither a peak nor its absence is seen
        return _NAN, 1.0  # aperiodic: no overshoot, no peak (seed 4.3.1)
    k1 = int(above[0])
    # the first overshoot lobe: from the first exceedance of 1 to the first return below
    # 1 - hysteresis (so noise at the crossing does not end it); later maxima (a wobbling hand
    # wheel, a second oscillation) are not the first peak
    back = np.flatnonzero(z[k1:] < 1.0 - hysteresis)
    k2 = k1 + int(back[0]) if back.size else z.size
    k = k1 + int(np.argmax(z[k1:k2]))  # first maximum if ties
    if z[k] < 1.0 + hysteresis:
        return _NAN, 1.0  # an overshoot below the hysteresis is not told apart from noise: aperiodic
    if k == 0 or k == z.size - 1:
        return _NAN, _NAN  # maximum at the record's edge (e.g. still rising): not a seen peak
    # Parabola through (t[k-1], a), (t[k], b), (t[k+1], c); x measured from t[k].
    h1, h2 = t[k] - t[k - 1], t[k + 1] - t[k]
    a, b, c = z[k - 1], z[k], z[k + 1]
    curv = ((a - b) * h2 + (c - b) * h1) / (h1 * h2 * (h1 + h2))  # leading coefficient
    if curv >= 0:
        return float(t[k]), float(b)  # flat top (a == b == c): keep the sample
    slope = ((c - b) - curv * h2 * h2) / h2
    x = min(max(-slope / (2.0 * curv), -h1), h2)
    return float(t[k] + x), float(b + slope * x + curv * x * x)


def aperiodic(t, y, y0: float, yss: float, hysteresis: float = 0.01, until: float = math.inf) -> bool:
    """True when the response has no overshoot lobe (see `peak_time`): it approaches its steady
    value without exceeding it by ``hysteresis`` before ``until``. Then `peak_time` does not
    apply (NaN), `overshoot_ratio` is 1 and `peak_value` the steady value. False when it has a
    peak, and when the peak is undefined for another reason (no response, a maximum at the
    record's edge, a record that ends before the response comes within ``hysteresis`` of 1)."""
    zp = _peak(t, y, y0, yss, hysteresis, until)
    return math.isnan(zp[0]) and zp[1] == 1.0


def peak_time(t, y, y0: float, yss: float, hysteresis: float = 0.01,
              until: float = math.inf) -> float:
    """ISO 7401 peak response time t_p: time of the first maximum, the largest z in the first
    lobe above 1 (from the first exceedance of 1 to the first return below 1 - ``hysteresis``,
    a fraction of the step, 1 % by default, so that noise at the crossing does not end it; a
    lobe whose maximum stays below 1 + ``hysteresis`` is no peak, and a lobe that starts after
    ``until`` — the end of the transient, in the pipeline ``analysis.steady_after`` — is not
    the first maximum "before it is settled", seed 4.3.1),
    refined by a parabola through the 3 samples around the discrete maximum (sub-sample
    accuracy).

    NaN for an aperiodic response (no overshoot, `aperiodic`): the seed (4.3.1) defines the
    peak time only "if the step response of the system possesses a maximum. Therefore
    overdamped systems do not have peak time as a performance metric" — such a response
    approaches its steady value as t grows, no finite time is its maximum's, and any number
    (the end of the window, `until`) would be the window's, not the vehicle's. The pipeline
    then judges the check not applicable when the simulation has no peak either, and FAIL
    when it has one. Also NaN if the maximum is the first or last sample (the record ends while
    still rising: the peak is not observed) or ``yss == y0``."""
    return _peak(t, y, y0, yss, hysteresis, until)[0]


def peak_value(t, y, y0: float, yss: float, hysteresis: float = 0.01,
               until: float = math.inf) -> float:
    """Output value at the peak (same definition as `peak_time`), in the output's unit,
    e.g. -0.445 g for a right turn (seed table 4.9, "maximum response").

    For an aperiodic response (no overshoot, `aperiodic`) it is the steady value ``yss``: the
    response never exceeds it, so its maximum response is the value it settles at (the same
    reading as `overshoot_ratio` = 1). NaN if the maximum is at the record's edge, the
    response never comes within ``hysteresis`` of ``yss``, or ``yss == y0``."""
    zp = _peak(t, y, y0, yss, hysteresis, until)
    if math.isnan(zp[0]) and zp[1] == 1.0:
        return float(yss)
    return _NAN if math.isnan(zp[1]) else float(y0 + zp[1] * (yss - y0))


def overshoot_ratio(t, y, y0: float, yss: float, hysteresis: float = 0.01,
                    until: float = math.inf) -> float:
    """Maximum overshoot ratio M_os = (y_peak - y0) / (yss - y0), e.g. 1.13 (seed 4.3.1,
    table 4.9).

    1 for an aperiodic response (no overshoot beyond ``hysteresis``, `aperiodic`): M_os is "the
    ratio of the maximum peak value of the response curve and the final steady state value"
    (seed 4.3.1); a response that never exceeds its steady value has that value as its
    maximum, so the ratio is 1 and the overshoot, "the amount larger than 1" that the seed's
    criterion takes its percentage of (4.3.2), is 0 (as is an overshoot stated as (maximum -
    steady-state value) / steady-state value, the form of ISO 7401's overshoot values). The
    seed calls the ratio "only applicable if the system is not overdamped": it carries no
    information about an overdamped system by itself, but a car that overshoots against a
    model that does not (or the reverse) is exactly the damping error the metric is for, so it
    stays a number and the check compares it. NaN if the maximum is at the record's edge (not
    observed), if the response never comes within ``hysteresis`` of ``yss`` (neither a peak
    nor its absence is observed) or ``yss == y0``."""
    return _peak(t, y, y0, yss, hysteresis, until)[1]


def settling_time(t, y, y0: float, yss: float, band: float = 0.05) -> float:
    """Settling time t_s: the time after which |z - 1| <= ``band`` for the rest of the record,
    interpolated at the last exit from the band (seed 4.3.1: bands of 1-10 %). NaN if the last
    sample is outside the band; ``t[0]`` if the record never leaves it."""
    band = _check_level("band", band)
    tz = _normalise(t, y, y0, yss)
    if tz is None:
        return _NAN
    t, z = tz
    outside = np.flatnonzero(np.abs(z - 1.0) > band)
    if outside.size == 0:
        return float(t[0])
    j = int(outside[-1])
    if j == z.size - 1:
        return _NAN
    edge = 1.0 + band if z[j] > 1.0 else 1.0 - band
    return _interp(t, z, j, edge)


#: The step-steer metrics (seed 4.3.1, ISO 7401).
METRICS: dict[str, MetricDef] = by_name(
    metric_def("steady_state_gain", steady_state_gain, "gain", "Steady-state gain", kind="gain"),
    metric_def("response_time", response_time, "s", "Response time", {"level": 0.9}),
    metric_def("rise_time", rise_time, "s", "Rise time", {"low": 0.1, "high": 0.9}),
    metric_def("delay_time", delay_time, "s", "Delay time", {"level": 0.5}),
    metric_def("peak_time", peak_time, "s", "Peak response time", {"hysteresis": 0.01},
               extremum_value_metric="peak_value"),
    metric_def("peak_value", peak_value, "output", "Peak value", {"hysteresis": 0.01},
               extremum_time_metric="peak_time"),
    metric_def("overshoot_ratio", overshoot_ratio, "1", "Overshoot ratio", {"hysteresis": 0.01}),
    metric_def("settling_time", settling_time, "s", "Settling time", {"band": 0.05}),
)
