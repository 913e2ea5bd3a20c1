"""Student-t intervals over repeated runs: metric intervals, the experimental data zone (EDZ)
and metric validity windows (MVW) (seed 4.3.2, "Aligning the Output Data", fig. 4.7; 4.3.3).

All intervals are two-sided: half width = t.ppf((1 + confidence) / 2, n - 1) * s / sqrt(n)
with the sample standard deviation s (ddof = 1). The one-sided coefficient of eq. 4.1 belongs
to steady-state detection only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vdspec.errors import AnalysisError


@dataclass(frozen=True)
class Interval:
    """Mean of n values and its two-sided Student-t confidence interval."""

    mean: float
    lower: float
    upper: float
    half_width: float
    std: float  # sample standard deviation (ddof = 1)
    n: int


@dataclass(frozen=True)
class ValidityWindow:
    """Metric validity window: CI of an extremum's time (``t``) and value (seed fig. 4.7)."""

    t: Interval
    value: Interval


def t_quantile(p: float, df) -> float:
    """Student-t quantile: the numbers of ``scipy.stats.t.ppf(p, df)`` from
    ``scipy.special.stdtrit``, which costs a fraction of importing scipy.stats."""
    from scipy.special import stdtrit

    q = stdtrit(df, p)
    return -q if p == 0 else q  # stdtrit gives +inf at p = 0, where ppf gives -inf


def _check_confidence(confidence: float) -> None:
    if not 0.0 < confidence < 1.0:
        raise AnalysisError(f"confidence must lie strictly between 0 and 1, got {confidence!r}",
                            hint="use e.g. 0.95 for a 95 % interval")


def t_interval(values, confidence: float = 0.95, what: str = "values") -> Interval:
    """Two-sided Student-t confidence interval of the mean of ``values`` (one per run).

    Raises AnalysisError for NaN values (the criterion layer decides about undefined metrics
    before calling) and for fewer than 2 values. ``what`` names the values in messages.
    """
    _check_confidence(confidence)
    v = np.asarray(values, dtype=float).ravel()
    bad = int(np.count_nonzero(np.isnan(v)))
    if bad:
        raise AnalysisError(
            f"{what}: {bad} of {v.size} values are NaN; an interval needs a defined value for "
            "every run",
            hint="drop or report the runs whose metric is undefined (no overshoot, never "
            "settles) before computing the interval")
    if v.size < 2:
        raise AnalysisError(
            f"{what}: an interval needs at least 2 runs, got {v.size}",
            hint="add runs to the maneuver, or compare with the allowance only "
            "(metrics_of_average)")
    if not np.all(np.isfinite(v)):
        raise AnalysisError(f"{what}: values must be finite, got inf",
                            hint="check the metric computation of every run")
    n = int(v.size)
    mean = float(v.mean())
    std = float(v.std(ddof=1))
    half = float(t_quantile(0.5 * (1.0 + confidence), n - 1) * std / np.sqrt(n))
    return Interval(mean=mean, lower=mean - half, upper=mean + half, half_width=half, std=std, n=n)


def edz(matrix, confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Experimental data zone: per-sample mean and Student-t CI over runs (seed 4.3.2).

    ``matrix`` has one aligned run per row and one grid sample per column. Returns
    ``(mean, lower, upper)``; a column with any NaN gives NaN in all three.
    """
    _check_confidence(confidence)
    m = np.asarray(matrix, dtype=float)
    if m.ndim != 2:
        raise AnalysisError(f"edz expects a 2-D array (runs x samples), got shape {m.shape}",
                            hint="stack the aligned runs with np.vstack")
    n = m.shape[0]
    if n < 2:
        raise AnalysisError(f"an experimental data zone needs at least 2 runs, got {n}",
                            hint="add runs to the maneuver")
    mean = m.mean(axis=0)
    std = m.std(axis=0, ddof=1)
    half = t_quantile(0.5 * (1.0 + confidence), n - 1) * std / np.sqrt(n)
    return mean, mean - half, mean + half


def mvw(times, values, confidence: float = 0.95) -> ValidityWindow:
    """Metric validity window (seed 4.3.2, fig. 4.7): the CI box of an extremum's time and
    value over runs, e.g. peak_time and peak_value of every run."""
    times = np.asarray(times, dtype=float).ravel()
    values = np.asarray(values, dtype=float).ravel()
    if times.size != values.size:
        raise AnalysisError(
            f"mvw needs one time and one value per run, got {times.size} times and "
            f"{values.size} values", hint="pass peak_time and peak_value of the same runs")
    return ValidityWindow(t=t_interval(times, confidence, what="MVW times"),
                          value=t_interval(values, confidence, what="MVW values"))
