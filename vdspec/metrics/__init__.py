"""Registry of metric functions on plain arrays (docs/design.md section 4; seed 4.3.1, ISO 7401).

``METRICS[name]`` describes how to call a metric: ``kind == "response"`` means
``func(t, y, y0, yss, **options)`` on the aligned output; ``kind == "gain"`` means
``func(y0, yss, u0, uss)``. ``unit`` is the unit of the value given the output signal:
``"s"`` for times, ``"output"`` for the output's own unit, ``"1"`` for ratios and ``"gain"`` for
output unit per input unit. The MVW pairing (seed fig. 4.7) is ``peak_time <-> peak_value``:
``extremum_value_metric`` on the time metric, ``extremum_time_metric`` on the value metric.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Callable, Mapping

from vdspec.metrics.step import (
    delay_time,
    overshoot_ratio,
    peak_time,
    peak_value,
    response_time,
    rise_time,
    settling_time,
    steady_state_gain,
)


@dataclass(frozen=True)
class MetricDef:
    """How to call one metric, its unit, default options and MVW pairing."""

    name: str
    func: Callable[..., float]
    unit: str  # "s" | "output" | "1" | "gain"
    options: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    title: str = ""
    # "response": func(t, y, y0, yss, **options); "gain": func(y0, yss, u0, uss)
    kind: str = "response"
    extremum_time_metric: str | None = None  # on an extremum's value: the metric giving its time
    extremum_value_metric: str | None = None  # on an extremum's time: the metric giving its value
    parts: tuple[str, ...] = ()  # one check per part (the lane change's halves and extrema)


def _def(name, func, unit, title, options=None, **kw) -> MetricDef:
    return MetricDef(name=name, func=func, unit=unit, title=title,
                     options=MappingProxyType(dict(options or {})), **kw)


METRICS: dict[str, MetricDef] = {
    m.name: m
    for m in (
        _def("steady_state_gain", steady_state_gain, "gain", "Steady-state gain", kind="gain"),
        _def("response_time", response_time, "s", "Response time", {"level": 0.9}),
        _def("rise_time", rise_time, "s", "Rise time", {"low": 0.1, "high": 0.9}),
        _def("delay_time", delay_time, "s", "Delay time", {"level": 0.5}),
        _def("peak_time", peak_time, "s", "Peak response time", {"hysteresis": 0.01},
             extremum_value_metric="peak_value"),
        _def("peak_value", peak_value, "output", "Peak value", {"hysteresis": 0.01},
             extremum_time_metric="peak_time"),
        _def("overshoot_ratio", overshoot_ratio, "1", "Overshoot ratio", {"hysteresis": 0.01}),
        _def("settling_time", settling_time, "s", "Settling time", {"band": 0.05}),
    )
}

#: Curve criteria of the frequency-response maneuvers (compare ``band``): the averaged
#: simulation's gain or phase over frequency must stay inside the experimental interval plus
#: allowance over the declared range (the EDZ analogue in frequency, seed 4.4.3).
def _curve(*_args, **_kw) -> float:
    raise TypeError("a curve criterion is judged by the pipeline over frequency, not called")


CURVE_METRICS: dict[str, MetricDef] = {
    "gain": MetricDef(name="gain", func=_curve, unit="gain",
                      title="Gain of the transfer function over frequency", kind="curve"),
    "phase": MetricDef(name="phase", func=_curve, unit="deg",
                       title="Phase of the transfer function over frequency", kind="curve"),
}


def registry_for(maneuver_type: str | None) -> dict[str, MetricDef]:
    """The metric registry of one maneuver type: metric names are per type (the step's
    ``steady_state_gain`` and the sine sweep's are different functions of different data)."""
    if maneuver_type == "iso7401-sine-sweep":
        from vdspec.metrics.frequency import FREQUENCY_METRICS

        return {**CURVE_METRICS, **FREQUENCY_METRICS}
    if maneuver_type == "iso7401-random-steer":
        from vdspec.metrics.frequency import FREQUENCY_METRICS

        return {**CURVE_METRICS, **FREQUENCY_METRICS, **RANDOM_STEER_TIME_METRICS}
    if maneuver_type == "iso3888-1-double-lane-change":
        return LANE_CHANGE_METRICS
    return METRICS


def _time_lag(t, u, y, max_lag: float = 1.0) -> float:
    from vdspec.metrics.lane_change import cross_correlation_lag

    return cross_correlation_lag(t, u, y, None, max_lag)


#: Time-domain metrics of a random-steer run (``kind == "time"``: ``func(t, u, y, **options)``
#: on the run's whole record, input ``u``, output ``y``): the lag of the output behind the input
#: by normalised cross-correlation (seed eq. 4.10, `vdspec.metrics.lane_change`).
RANDOM_STEER_TIME_METRICS: dict[str, MetricDef] = {
    "time_lag": _def("time_lag", _time_lag, "s",
                     "Time lag of the output behind the input (cross-correlation)",
                     {"max_lag": 1.0}, kind="time"),
}


def _lane_change(*_args, **_kw) -> float:
    raise TypeError("the lane-change metrics are computed together by "
                    "vdspec.metrics.lane_change.lane_change_metrics")


HALVES = ("half1", "half2")
EXTREMA = ("extremum1", "extremum2", "extremum3", "extremum4")
PART_TITLES = {"half1": "first half", "half2": "second half", "extremum1": "first extremum",
               "extremum2": "second extremum", "extremum3": "third extremum",
               "extremum4": "fourth extremum"}

#: Double lane change metrics (seed 4.5.1, ``kind == "lane_change"``): all are computed at once
#: per run and output by `vdspec.metrics.lane_change.lane_change_metrics`; a metric with parts
#: gives one check per half or per extremum (`lane_change_key` maps a part to the value's name).
LANE_CHANGE_METRICS: dict[str, MetricDef] = {
    m.name: m
    for m in (
        _def("lag", _lane_change, "s", "Overall time lag (cross-correlation, eq. 4.10)",
             kind="lane_change"),
        _def("half_lag", _lane_change, "s", "Time lag per half (cross-correlation, eq. 4.10)",
             kind="lane_change", parts=HALVES),
        _def("lag_ratio", _lane_change, "1", "Ratio of the time lags (second half / first half)",
             kind="lane_change"),
        _def("extremum_time", _lane_change, "s",
             "Times of the four extrema (from the reference point of their half)",
             kind="lane_change", parts=EXTREMA, extremum_value_metric="extremum_value"),
        _def("extremum_value", _lane_change, "output", "Values of the four extrema",
             kind="lane_change", parts=EXTREMA, extremum_time_metric="extremum_time"),
        _def("peak_ratio", _lane_change, "gain",
             "Ratio of the maximum output to the maximum input per half", kind="lane_change",
             parts=HALVES),
        _def("peak_ratio_ratio", _lane_change, "1",
             "Ratio of the peak ratios (second half / first half)", kind="lane_change"),
    )
}


def lane_change_key(metric: str, part: str | None) -> str:
    """Name of a lane-change value in `lane_change_metrics`' dict: ``half_lag``/``half2`` ->
    ``lag_2``, ``extremum_value``/``extremum3`` -> ``extremum_value_3``."""
    if not part:
        return metric
    k = part[-1]
    return {"half_lag": f"lag_{k}", "peak_ratio": f"peak_ratio_{k}"}.get(metric, f"{metric}_{k}")


__all__ = [
    "CURVE_METRICS",
    "LANE_CHANGE_METRICS",
    "PART_TITLES",
    "lane_change_key",
    "METRICS",
    "registry_for",
    "MetricDef",
    "delay_time",
    "overshoot_ratio",
    "peak_time",
    "peak_value",
    "response_time",
    "rise_time",
    "settling_time",
    "steady_state_gain",
]
