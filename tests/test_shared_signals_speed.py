"""The faster shared signal helpers (issue 9) against what they replace: `cross_correlation_lag`
by `np.correlate` against the sliding-window product it had (lags within 1e-9 relative, on its
own and through the lane-change analysis), `check_record`'s fast path against its full checks
(the same verdict and message), `align_signals` against `align` per signal (the same values and
messages), `check_signal` against `check_record`."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
from numpy.lib.stride_tricks import sliding_window_view

sys.path.insert(0, str(Path(__file__).parent))
import synthetic_lane_change as slc  # noqa: E402

from vdspec.errors import AnalysisError  # noqa: E402
from vdspec.signals import steady_state  # noqa: E402
from vdspec.signals.align import align, align_signals  # noqa: E402
from vdspec.signals.correlation import check_levels, cross_correlation_lag, pair  # noqa: E402
from vdspec.signals.steady_state import check_record, check_signal  # noqa: E402

REL = 1e-9


def sliding_window_lag(t, u, y, window=None, max_lag=0.5, u0=0.0, y0=0.0) -> float:
    """`cross_correlation_lag` as it was before np.correlate (main at 75e915c): the windowed
    input against every shift of the zero-padded output as a sliding-window matrix product."""
    t, u, y = pair(t, u, y)
    check_levels(u0=u0, y0=y0)
    n = t.size
    dt = (t[-1] - t[0]) / (n - 1)
    K = int(round(max_lag / dt))
    if window is None:
        i0, i1 = 0, n
    else:
        ta, tb = (float(w) for w in window)
        tol = 1e-9 * max(1.0, abs(ta), abs(tb))
        i0 = int(np.searchsorted(t, ta - tol, side="left"))
        i1 = int(np.searchsorted(t, tb + tol, side="right"))
    m = i1 - i0
    f = u[i0:i1] - u0
    gp = np.concatenate((np.zeros(K), y - y0, np.zeros(K)))
    g = sliding_window_view(gp[i0:i1 + 2 * K], m)
    r = g @ f
    eg = np.einsum("ij,ij->i", g, g)
    ef = float(f @ f)
    with np.errstate(divide="ignore", invalid="ignore"):
        rho = np.where(eg > 0, r / np.sqrt(ef * eg), -np.inf) if ef > 0 else np.full(r.size,
                                                                                   -np.inf)
    k = int(np.argmax(rho))
    if not rho[k] > 0 or k == 0 or k == rho.size - 1:
        return math.nan
    a, b, c = rho[k - 1], rho[k], rho[k + 1]
    den = a - 2.0 * b + c
    delta = 0.5 * (a - c) / den if den < 0 else 0.0
    return float((k - K + delta) * dt)


def _close(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= REL * max(abs(a), abs(b))


def _record(seed: int, n: int = 1200, dt: float = 0.01, delay: float = 0.137):
    rng = np.random.default_rng(seed)
    t = 3.0 + np.arange(n) * dt
    u = np.sin(2 * np.pi * 0.6 * t) * np.exp(-0.5 * ((t - t.mean()) / 3.0) ** 2)
    y = 1.7 * np.interp(t - delay, t, u) + rng.normal(0.0, 0.02, n)
    return t, u + rng.normal(0.0, 0.01, n), y


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("window,max_lag,levels", [
    (None, 0.5, (0.0, 0.0)),
    ((5.0, 9.0), 0.5, (0.0, 0.0)),
    ((3.0, 4.0), 0.5, (0.02, -0.1)),      # at the record's start: the shifts run off the record
    ((13.5, 14.99), 0.3, (0.0, 0.05)),    # at its end
    ((8.0, 8.02), 0.5, (0.0, 0.0)),       # 3 samples, far fewer than the shifts
    ((4.0, 12.0), 2.0, (0.0, 0.0)),
])
def test_lag_matches_the_sliding_window_product(seed, window, max_lag, levels):
    t, u, y = _record(seed)
    new = cross_correlation_lag(t, u, y, window, max_lag, *levels)
    old = sliding_window_lag(t, u, y, window, max_lag, *levels)
    assert _close(new, old), (new, old)


def test_lag_of_quiet_shifts_and_a_silent_output_as_before():
    t = np.arange(600) * 0.01
    u = np.where((t > 2) & (t < 3), np.sin(np.pi * (t - 2)), 0.0)
    y = np.interp(t - 0.2, t, u)  # zero outside 2.2-3.2 s: many shifts see no output at all
    for window in (None, (1.5, 3.5), (0.0, 1.0)):
        new, old = cross_correlation_lag(t, u, y, window), sliding_window_lag(t, u, y, window)
        assert _close(new, old), (window, new, old)
    assert math.isnan(cross_correlation_lag(t, u, np.zeros(t.size)))
    assert cross_correlation_lag(t, u, y, (1.5, 3.5)) == pytest.approx(0.2, abs=1e-9)


def _floats(x, y, path=""):
    """Pairs of differing numbers of two result documents of one shape, with their path."""
    if isinstance(x, (np.ndarray, np.generic)):
        x, y = x.tolist(), np.asarray(y).tolist()
    if isinstance(x, dict):
        assert set(x) == set(y), path
        for k in x:
            yield from _floats(x[k], y[k], f"{path}.{k}")
    elif isinstance(x, (list, tuple)):
        assert len(x) == len(y), path
        for i, (a, b) in enumerate(zip(x, y, strict=True)):
            yield from _floats(a, b, f"{path}[{i}]")
    elif isinstance(x, float) and isinstance(y, float):
        if not (x == y or (math.isnan(x) and math.isnan(y))):
            yield path, x, y
    else:
        assert x == y or (x != x and y != y), (path, x, y)


def test_lane_change_results_match_the_sliding_window_lag(tmp_path):
    """The whole lane-change analysis (every lag, check and bound) within 1e-9 relative."""
    from vdspec.maneuvers.lane_change import metrics, pipeline
    from vdspec.results import validate
    from vdspec.spec import load_spec

    slc.write_runs(tmp_path / "runs")
    spec = load_spec(slc.make_project(tmp_path / "p", runs_from=tmp_path / "runs"))
    new = validate(spec)["maneuvers"][0]
    with mock.patch.object(metrics, "cross_correlation_lag", sliding_window_lag), \
            mock.patch.object(pipeline, "cross_correlation_lag", sliding_window_lag):
        old = validate(spec)["maneuvers"][0]
    assert new["error"] is None and old["error"] is None
    bad = [(p, a, b) for p, a, b in _floats(new, old) if not _close(a, b)]
    assert not bad, bad[:5]


# check_record: the fast path takes a record only where the full checks pass it

def _outcome(t, y, **kw):
    try:
        out = check_record(t, y, **kw)
    except AnalysisError as exc:
        return ("error", str(exc), exc.hint)
    return ("ok", out[0].tobytes(), out[1].tobytes())


def _records():
    t = np.arange(500) * 0.01
    y = np.sin(t)
    jitter = t.copy()
    jitter[7] += 0.01 * 1e-6 * 0.999  # just inside the uniform tolerance
    beyond = t.copy()
    beyond[7] += 0.01 * 1e-6 * 1.5  # just outside
    return [
        (t, y), (t + 1234.5, y), (t, y.astype(np.float32)), (list(t), list(y)),
        (jitter, y), (beyond, y), (t[::-1], y), (np.zeros(500), y), (np.full(500, 2.0), y),
        (np.where(np.arange(500) == 9, t[8], t), y),
        (t, np.where(t > 2, np.nan, y)), (np.where(t > 2, np.inf, t), y),
        (t, np.full(500, 1e308)), (t * 1e306, y),  # finite values of an overflowing sum
        (t, np.where(np.arange(500) == 3, -np.inf, y)),
        (t, y[:-1]), (t[:1], y[:1]), (t[:2], y[:2]), (t.reshape(20, 25), y.reshape(20, 25)),
        (t, y.reshape(20, 25)), (np.float64(1.0), 2.0),
        (np.concatenate((t[:250], t[250:] + 0.005)), y),  # one longer interval: non-uniform
    ]


@pytest.mark.parametrize("kw", [{}, {"uniform": False}, {"finite_y": False},
                                {"uniform": False, "finite_y": False, "name": "r"}])
def test_check_record_fast_path_gives_the_full_checks_verdict(kw):
    for i, (t, y) in enumerate(_records()):
        fast = _outcome(t, y, **kw)
        with mock.patch.object(steady_state, "_finite", lambda x: False):  # the full checks only
            full = _outcome(t, y, **kw)
        assert fast == full, (i, fast[:2], full[:2])


def test_check_record_returns_float64_input_itself():
    t, y = np.arange(100) * 0.01, np.ones(100)
    ct, cy = check_record(t, y)
    assert ct is t and cy is y


def test_check_signal_as_check_record():
    t = np.arange(100) * 0.01
    for y in (np.ones(100), [1.0] * 100, np.ones(99), np.where(t > 0.5, np.nan, 1.0),
              np.ones((100, 1))):
        for finite in (True, False):
            try:
                want: tuple = ("ok", check_record(t, y, name="r", finite_y=finite)[1].tobytes())
            except AnalysisError as exc:
                want = ("error", str(exc))
            try:
                got: tuple = ("ok", check_signal(t, y, name="r", finite=finite).tobytes())
            except AnalysisError as exc:
                got = ("error", str(exc))
            assert got == want


# align_signals: align of each signal, the time vector checked once

def test_align_signals_is_align_of_each_signal():
    t = np.arange(300) * 0.01 + 0.003
    sig: dict = {"a": np.sin(t), ("simulation", "r"): np.where(t > 2.5, np.nan, t ** 2),
                 "c": list(np.cos(t))}
    grid = np.arange(-120, 200) * 0.01
    out = align_signals(t, sig, 1.2, grid)
    assert list(out) == list(sig)
    for key, y in sig.items():
        assert np.array_equal(out[key], align(t, y, 1.2, grid), equal_nan=True)
    assert align_signals(t, {}, 1.2, grid) == {}


@pytest.mark.parametrize("t,sig,t_ref", [
    (np.arange(10.0)[::-1], {"a": np.ones(10), "b": np.ones(10)}, 1.0),
    (np.arange(10.0), {"a": np.ones(9), "b": np.ones(10)}, 1.0),
    (np.arange(10.0), {"a": np.ones(10), "b": np.ones(9)}, 1.0),
    (np.arange(10.0), {"a": np.ones(10), "b": np.ones((10, 2))}, 1.0),
    (np.arange(10.0), {"a": np.ones(10), "b": np.ones(10)}, math.nan),
])
def test_align_signals_fails_as_align(t, sig, t_ref):
    with pytest.raises(AnalysisError) as first:
        for y in sig.values():
            align(t, y, t_ref, np.arange(3.0))
    with pytest.raises(AnalysisError) as both:
        align_signals(t, sig, t_ref, np.arange(3.0))
    assert (str(both.value), both.value.hint) == (str(first.value), first.value.hint)
