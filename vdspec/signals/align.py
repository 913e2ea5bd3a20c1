"""Alignment of runs to their reference time on a common relative grid (seed 4.3.2/4.3.3,
"Aligning the Output Data": linear interpolation to a 0.01 s grid with zero at the 50 % point).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TypeVar

import numpy as np

from vdspec.errors import AnalysisError
from vdspec.signals.steady_state import check_record, check_signal

K = TypeVar("K")


def align(t, y, t_ref: float, grid) -> np.ndarray:
    """Values of ``y`` at the times ``t_ref + grid``, by linear interpolation (np.interp).

    Grid points outside ``[t[0], t[-1]]`` give NaN: the record is neither extrapolated nor
    clamped. NaN samples in ``y`` propagate to the neighbouring grid points.
    """
    return align_signals(t, {"y": y}, t_ref, grid)["y"]


def align_signals(t, signals: Mapping[K, np.ndarray], t_ref: float, grid) -> dict[K, np.ndarray]:
    """`align` of several signals of one run, ``{key: y}`` each sampled on ``t``, with the
    same keys: ``t`` is checked and the grid shifted once for all of them (messages as
    `align`'s; no signals: ``{}``)."""
    items = list(signals.items())
    if not items:
        return {}
    t, first = check_record(t, items[0][1], uniform=False, finite_y=False)
    if not np.isfinite(t_ref):
        raise AnalysisError(f"t_ref must be a finite time in s, got {t_ref!r}",
                            hint="compute it with reference_time()")
    x = t_ref + np.asarray(grid, dtype=float)
    out = {}
    for i, (key, y) in enumerate(items):
        y = first if i == 0 else check_signal(t, y, finite=False)
        out[key] = np.interp(x, t, y, left=np.nan, right=np.nan)
    return out


def common_grid(records, dt: float) -> np.ndarray:
    """Relative grid ``k * dt`` (integer k, so 0 is exact) covered by every run.

    ``records`` holds ``(t, t_ref)`` per run; the grid is the intersection of the ranges
    ``[t[0] - t_ref, t[-1] - t_ref]``, shrunk where rounding would put ``t_ref + k*dt`` outside a
    record, so that `align` gives finite values on it for every run.
    """
    if not (np.isfinite(dt) and dt > 0):
        raise AnalysisError(f"dt must be a positive time step in s, got {dt!r}",
                            hint="the seed aligns on a 0.01 s grid")
    records = list(records)
    if not records:
        raise AnalysisError("common_grid needs at least one run, got none",
                            hint="pass one (t, t_ref) pair per run")
    spans = []
    for i, (t, t_ref) in enumerate(records):
        t = np.asarray(t, dtype=float)
        if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)) or not np.isfinite(t_ref):
            raise AnalysisError(
                f"run {i}: expected a 1-D finite time vector of at least 2 samples and a finite "
                "reference time", hint="pass (t, reference_time(...)) for every run")
        spans.append((float(t[0]), float(t[-1]), float(t_ref)))
    lo = max(a - r for a, _, r in spans)
    hi = min(b - r for _, b, r in spans)
    k0 = math.ceil(lo / dt - 1e-9)
    k1 = math.floor(hi / dt + 1e-9)
    # trim points that rounding puts just outside a record
    while k0 <= k1 and any(r + k0 * dt < a for a, _, r in spans):
        k0 += 1
    while k1 >= k0 and any(r + k1 * dt > b for _, b, r in spans):
        k1 -= 1
    if k0 > k1:
        raise AnalysisError(
            f"the {len(records)} runs share no common time range around their reference times "
            f"(relative range {lo:.4g} s to {hi:.4g} s is empty at dt = {dt:g} s)",
            hint="check the reference times; drop runs that do not cover the step")
    return np.arange(k0, k1 + 1, dtype=float) * dt
