"""The report's series reduction to pixel resolution (vdspec/report/svg.py, docs/report.md): the
min/max-per-column envelope, the thinning after it and the path data on the 0.1 px grid."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vdspec.report import svg

finite = st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False)


@st.composite
def series(draw, min_size: int = 0):
    """Pixel columns of a time series (non-decreasing x in [0, width)) and any values."""
    width = draw(st.integers(1, 80))
    n = draw(st.integers(min_size, 300))
    x = np.sort(np.array(draw(st.lists(st.floats(0, width, exclude_max=True), min_size=n, max_size=n))))
    y = np.array(draw(st.lists(finite, min_size=n, max_size=n)))
    return x, y, width


@settings(max_examples=200, deadline=None)
@given(series(min_size=1))
def test_the_envelope_keeps_each_columns_extremes_its_ends_and_the_order(s):
    x, y, width = s
    keep = svg.envelope(x, y, width)
    if len(x) <= width:  # a series shorter than the columns is drawn whole
        assert keep.tolist() == list(range(len(x)))
        return
    assert keep[0] == 0 and keep[-1] == len(x) - 1  # endpoints
    assert np.all(np.diff(keep) > 0)  # time order, no sample twice
    cols = np.floor(x)
    assert len(keep) <= 4 * len(np.unique(cols)) <= 4 * width
    for c in np.unique(cols):  # per pixel column: the same lowest and highest value (peaks kept)
        mine, kept = y[cols == c], y[keep][cols[keep] == c]
        assert kept.min() == mine.min() and kept.max() == mine.max()
        assert kept[0] == mine[0] and kept[-1] == mine[-1]  # first and last of the column


def test_a_short_series_is_unchanged_and_a_long_one_is_at_most_four_points_a_column():
    x = np.linspace(0, 99.99, 100)
    assert svg.envelope(x, np.sin(x), 100).tolist() == list(range(100))
    x = np.linspace(0, 99.999, 100_000)
    y = np.random.default_rng(1).normal(size=x.size)
    keep = svg.envelope(x, y, 100)
    assert len(keep) <= 400
    assert y[keep].max() == y.max() and y[keep].min() == y.min()


def _rdp(pts: list[tuple[float, float]], tol: float) -> list[int]:
    """Ramer-Douglas-Peucker, recursive, in plain Python: the reference of ``svg._thin``."""
    keep = {0, len(pts) - 1}
    stack = [(0, len(pts) - 1)]
    while stack:
        a, b = stack.pop()
        (ax, ay), (bx, by) = pts[a], pts[b]
        dx, dy = bx - ax, by - ay
        length = math.hypot(dx, dy)
        far, far_d = -1, tol
        for i in range(a + 1, b):
            px, py = pts[i]
            d = abs(dy * (px - ax) - dx * (py - ay)) / length if length > 0 else math.hypot(px - ax, py - ay)
            if d > far_d:
                far, far_d = i, d
        if far >= 0:
            keep.add(far)
            stack += [(a, far), (far, b)]
    return sorted(keep)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 700), st.floats(0, 400)), min_size=svg.THIN_FROM + 1, max_size=200))
def test_thinning_is_the_recursive_algorithms_result(pts):
    px, py = (np.array(v) for v in zip(*pts, strict=True))
    assert svg._thin(px, py).tolist() == _rdp(pts, svg.THIN_TOLERANCE)


def _points(d: str) -> np.ndarray:
    """The absolute points of path data "M x y l dx dy ..." (what a browser draws)."""
    assert d.startswith("M")
    head, _, tail = d[1:].partition("l")
    number = r"-?(?:\d+(?:\.\d*)?|\.\d+)"
    start = [float(v) for v in re.findall(number, head)]
    steps = np.array([float(v) for v in re.findall(number, tail)]).reshape(-1, 2)
    return np.cumsum(np.vstack([start, steps]), axis=0)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(-2000, 2000), st.floats(-2000, 2000)), min_size=1, max_size=60))
def test_path_data_is_on_the_tenth_pixel_grid_without_accumulated_error(pts):
    px, py = (np.array(v) for v in zip(*pts, strict=True))
    drawn = _points(svg._d(px, py))
    assert drawn.shape == (len(pts), 2)
    assert np.abs(drawn - np.column_stack((px, py))).max() <= 0.05 + 1e-6


def _line_path(text: str) -> np.ndarray:
    return _points(re.findall(r'<path class="line"[^>]*d="([^"]+)"', text)[0])


@pytest.mark.parametrize("reduce", [True, False])
def test_a_long_series_keeps_its_one_sample_spike(monkeypatch, reduce):
    monkeypatch.setattr(svg, "REDUCE", reduce)
    t = np.linspace(0.0, 10.0, 50_001)
    y = np.sin(t) + 0.01 * np.random.default_rng(2).normal(size=t.size)
    y[31_234] = 3.0  # one sample: a peak narrower than a pixel column
    plot = svg.Plot(x=t, title="t", desc="d", x_label="t", y_label="y", id="p", lines=[svg.Line("y", y)],
                    legend=False)
    text = svg.render(plot)
    drawn = _line_path(text)
    top = drawn[:, 1].min()  # the highest value is the smallest pixel y
    frame = svg._Frame(plot, 0.0, 10.0, *svg.nice_range(float(y.min()), 3.0), 0)
    assert top == pytest.approx(frame.py(3.0), abs=0.05)
    if reduce:
        assert len(drawn) <= 4 * 628 and len(text) < 60_000  # pixel resolution, not 50 001 points
    else:
        assert len(drawn) == t.size


@settings(max_examples=60, deadline=None)
@given(st.lists(st.lists(st.tuples(st.floats(0, 100), st.floats(0, 400)), min_size=2, max_size=150), max_size=5))
def test_reducing_a_plots_curves_together_is_reducing_each(curves):
    arrays = [(np.sort(np.array([p[0] for p in c])), np.array([p[1] for p in c])) for c in curves]
    together = svg._reduce(arrays, 50)
    for (px, py), (rx, ry) in zip(arrays, together, strict=True):
        k = svg.envelope(px, py, 50)
        t = svg._thin(px[k], py[k])
        assert rx.tolist() == px[k][t].tolist() and ry.tolist() == py[k][t].tolist()
