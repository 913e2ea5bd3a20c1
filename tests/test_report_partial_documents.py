"""The report draws what a results document has: bugs found while making vdspec/report and the
maneuvers' report sections type-check (mypy), each with its regression test."""

from __future__ import annotations

import copy
from types import MappingProxyType

from vdspec.report import render_html, svg

T = [i * 0.1 for i in range(-10, 31)]
MEAN = [0.0 if t < 0 else min(t, 1.0) for t in T]
MVW = {
    "metric": "peak",
    "t": {"mean": 1.0, "lower": 0.9, "upper": 1.1},
    "value": {"mean": 1.0, "lower": 0.95, "upper": 1.05},
    "simulation": {"t": 1.05, "value": 1.02},
}


def _edz(**kw):
    return svg.edz_plot(id="p", title="t", quantity="Yaw rate", display_unit="deg/s", display_scale=1.0,
                        t=T, mean=MEAN, lower=[v - 0.1 for v in MEAN], upper=[v + 0.1 for v in MEAN],
                        simulation=MEAN, **kw)


# -- an MVW given as a Mapping that is not a dict ----------------------------------------------
# The HTML view accepts any Mapping as a document object (html._d, isinstance(mvw, Mapping)) and
# passed it on to svg.edz_plot, which only drew dicts: the box, the simulation's extremum and the
# detail plot were silently dropped (mypy: Mapping passed where dict was declared).


def test_an_mvw_mapping_that_is_not_a_dict_is_drawn():
    as_dict = _edz(mvw=MVW)
    assert 'class="box"' in as_dict
    assert _edz(mvw=MappingProxyType(MVW)) == as_dict


def test_the_detail_plot_and_limits_of_an_mvw_mapping():
    detail = _edz(mvw=MappingProxyType(MVW), detail=True)
    assert detail != ""
    assert detail == _edz(mvw=MVW, detail=True)
    assert svg.mvw_limits(MappingProxyType(MVW)) == svg.mvw_limits(MVW) is not None


def test_lane_change_windows_given_as_mappings_are_drawn():
    box = {**MVW, "extremum": 1}
    as_dict = _edz(mvws=[box])
    assert 'class="box mvw"' in as_dict
    assert _edz(mvws=[MappingProxyType(box)]) == as_dict


# -- the sine with dwell: an amplitude without nominal and scalar -------------------------------
# x = float(nominal if finite else scalar) raised TypeError for an amplitude whose nominal and
# scalar are both null (mypy: float(Any | None)), so the whole report failed to render.

SWD = {
    "id": "SWD",
    "type": "fmvss126-sine-with-dwell",
    "signals": {"yaw_rate": {"unit": "rad/s", "display_unit": "deg/s", "display_scale": 57.29577951308232}},
    "amplitudes": [
        {"label": "5A", "direction": "left", "nominal": 5.0, "scalar": 5.02,
         "metrics": {"yaw_rate_ratio_1s": {"signal": "yaw_rate",
                                           "experiment": {"mean": 0.1, "lower": 0.05, "upper": 0.15},
                                           "simulation": {"mean": 0.12, "average": 0.11}}}},
        {"label": "6A", "direction": "left", "nominal": 6.0, "scalar": 6.01,
         "metrics": {"yaw_rate_ratio_1s": {"signal": "yaw_rate",
                                           "experiment": {"mean": 0.2, "lower": 0.15, "upper": 0.25},
                                           "simulation": {"mean": 0.22, "average": 0.21}}}},
    ],
}


def _swd_doc(amplitudes):
    m = copy.deepcopy(SWD)
    m["amplitudes"] = amplitudes
    return {"schema": "vdspec-results/1", "maneuvers": [m]}


def _plot_ids(page: str) -> list[str]:
    head = '<svg xmlns="http://www.w3.org/2000/svg" class="plot" id="'
    return [part.split('"', 1)[0] for part in page.split(head)[1:]]


def test_an_amplitude_without_nominal_and_scalar_does_not_break_the_report():
    good = copy.deepcopy(SWD["amplitudes"])
    bad = {**copy.deepcopy(good[1]), "label": "?", "nominal": None, "scalar": None}
    page = render_html(_swd_doc([*good, bad]))
    assert "plot-SWD-yaw_rate_ratio_1s-left" in _plot_ids(page)
    # it is left out of the figure; the others are drawn as without it
    ref = render_html(_swd_doc(good))

    def fig(p: str) -> str:
        return p.split('id="plot-SWD-yaw_rate_ratio_1s-left"', 1)[1].split("</svg>", 1)[0]

    assert fig(page) == fig(ref)


def test_a_direction_with_no_amplitude_to_draw_has_no_figure():
    bad = {**copy.deepcopy(SWD["amplitudes"][0]), "direction": "right", "nominal": None, "scalar": None}
    page = render_html(_swd_doc([*copy.deepcopy(SWD["amplitudes"]), bad]))
    ids = _plot_ids(page)
    assert "plot-SWD-yaw_rate_ratio_1s-left" in ids
    assert "plot-SWD-yaw_rate_ratio_1s-right" not in ids


# -- the steady-state circular cross plot: a gap in the simulated curve ------------------------
# json_num writes NaN as null; float(None) of the curve's value or band half-width raised
# TypeError, so the whole report failed to render.


def _ssc_doc(value, half_width):
    plot = {"y": "steering_wheel_angle", "up_to": 4.0,
            "simulation": {"lateral_acceleration": [1.0, 2.0, 3.0, 4.0], "value": value,
                           "half_width": half_width},
            "measured": {"lateral_acceleration": [1.1, 2.9], "value": [0.02, 0.05], "run": ["r1", "r2"],
                         "inside": [True, False]}}
    return {"schema": "vdspec-results/1",
            "maneuvers": [{"id": "SSC", "type": "iso4138-steady-state-circular", "checks": [],
                           "cross_plots": {"SSC/steer/steering_wheel_angle/band": plot}}]}


def test_a_gap_in_the_simulated_cross_plot_curve_is_drawn_as_a_gap():
    whole = render_html(_ssc_doc([0.01, 0.03, 0.05, 0.07], [0.002] * 4))
    gap = render_html(_ssc_doc([0.01, None, 0.05, 0.07], [0.002, None, 0.002, 0.002]))
    for page in (whole, gap):
        assert any(i.startswith("plot-SSC") for i in _plot_ids(page)), _plot_ids(page)
    assert gap != whole
