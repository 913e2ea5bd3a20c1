"""Time lag of an output behind an input by normalised cross-correlation (seed 4.5.1, eq. 4.10),
shared by the double lane change (per half) and the random steer (over the whole record).

Lag (eq. 4.10, ``R(tau) = integral f(t) g(t + tau) dt``): ``f = u - u0`` over the window,
``g = y - y0`` over the whole record (zero outside it). The lag maximises the normalised
correlation ``rho(k) = sum f[n] g[n+k] / sqrt(sum f[n]^2 * sum g[n+k]^2)`` over
``|k dt| <= max_lag``; the normalisation makes a pure delay come out exactly even where a half's
boundary cuts a non-zero signal, and where ``g`` is quiet at both ends of the shifted window it
does not move the maximum of eq. 4.10. A parabola through ``rho`` at ``k* - 1, k*, k* + 1``
gives the sub-sample lag. Sign: positive = the output lags the input
(``y(t) = u(t - d)`` gives ``+d``). NaN if the best correlation is not positive (the output is
anti-correlated: check its sign convention) or lies at ``+-max_lag`` (not found in the range).
"""

from __future__ import annotations

import math

import numpy as np

from vdspec.errors import AnalysisError
from vdspec.signals.steady_state import check_record, check_signal

_NAN = float("nan")


def pair(t, u, y) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``t``, ``u``, ``y`` checked as one record (finite, uniform, the same length)."""
    t, u = check_record(t, u, name="u")
    return t, u, check_signal(t, y, name="y")


def check_levels(**levels) -> None:
    """Every level a finite number (the entry steady values subtracted from the signals)."""
    for name, value in levels.items():
        if not math.isfinite(float(value)):
            raise AnalysisError(f"{name} must be a finite level, got {value!r}",
                                hint="pass the entry steady value (0 for signals that start "
                                "from zero)")


def cross_correlation_lag(t, u, y, window: tuple[float, float] | None = None,
                          max_lag: float = 0.5, u0: float = 0.0, y0: float = 0.0) -> float:
    """Time lag (s) of output ``y`` behind input ``u`` by cross-correlation (seed eq. 4.10;
    definition in the module doc). ``window = (t_a, t_b)``: the input's samples used (None:
    the whole record, the seed's overall lag); ``max_lag`` (s): the lag range searched;
    ``u0``, ``y0``: the levels subtracted (the entry steady values). Positive = output lags."""
    t, u, y = pair(t, u, y)
    check_levels(u0=u0, y0=y0)
    n = t.size
    dt = (t[-1] - t[0]) / (n - 1)
    if not (math.isfinite(max_lag) and max_lag > 0):
        raise AnalysisError(f"max_lag must be a positive duration in s, got {max_lag!r}",
                            hint="the default is 0.5 s; vehicle responses lag by 0.05-0.5 s")
    K = int(round(max_lag / dt))
    if K < 2:
        raise AnalysisError(f"max_lag {max_lag:g} s is only {K} sample(s) at dt = {dt:g} s; "
                            "the lag search needs at least 2", hint=f"use max_lag >= {2 * dt:g} s")
    if window is None:
        i0, i1 = 0, n
    else:
        ta, tb = (float(w) for w in window)
        tol = 1e-9 * max(1.0, abs(ta), abs(tb))
        i0 = int(np.searchsorted(t, ta - tol, side="left"))
        i1 = int(np.searchsorted(t, tb + tol, side="right"))
    m = i1 - i0
    if m < 3:
        raise AnalysisError(f"the correlation window {window!r} holds {max(m, 0)} samples of the "
                            f"record {t[0]:g}-{t[-1]:g} s; at least 3 are needed",
                            hint="pass a window inside the record, e.g. (t[0], split)")
    f = u[i0:i1] - u0
    # g[n + k - K] for n in the window and k = 0..2K, zero outside the record
    seg = np.zeros(m + 2 * K)
    lo, hi = max(i0 - K, 0), min(i1 + K, n)
    seg[lo - i0 + K:hi - i0 + K] = y[lo:hi] - y0
    r = np.correlate(seg, f, "valid")  # r[k] = sum f[n] g[n + k - K]
    eg = np.correlate(seg * seg, np.ones(m), "valid")  # sum g[n + k - K]^2
    ef = float(f @ f)
    with np.errstate(divide="ignore", invalid="ignore"):
        rho = np.where(eg > 0, r / np.sqrt(ef * eg), -np.inf) if ef > 0 else np.full(r.size,
                                                                                   -np.inf)
    k = int(np.argmax(rho))
    if not rho[k] > 0 or k == 0 or k == rho.size - 1:
        return _NAN
    a, b, c = rho[k - 1], rho[k], rho[k + 1]
    den = a - 2.0 * b + c
    delta = 0.5 * (a - c) / den if den < 0 else 0.0
    return float((k - K + delta) * dt)
