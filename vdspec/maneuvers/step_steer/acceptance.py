"""Run acceptance gates (issue 10, item 5): the conditions a run must meet to count at all.

A gate measures one condition of a run and compares its magnitude with a limit from the
maneuver's ``analysis.acceptance`` (``acceptance: off``: no gate). A run failing one is
*rejected*: `rejection` turns its failures into the `AnalysisError` that the plug-in's
``make_cut`` raises, so the sine sweep's `cut_runs` leaves it out of every check (a
``run-excluded`` warning, ``runs[].left_out``) and fewer than two runs left is the maneuver's
ERROR, with every run and its reason named. The generic part (`Gate`, `Measured`, `Failure`,
`limits`, `judge`, `rejection`) knows nothing of the step steer; a plug-in adds its gates as a
tuple of `Gate` over its own prepared run. The step steer's gates (`STEP_GATES`, seed 4.3.1,
"Step Input Maneuver in Vehicle Dynamics", after ISO 7401):

* ``ramp_rise_time`` (0.15 s): "the rise time between 10% and 90% [of the steering-wheel angle]
  should not exceed 0.15 s" - between the step levels the pipeline finds (0 % and 100 %),
  linearly interpolated crossings (`metrics.rise_time`);
* ``speed`` (2 km/h): "acceptable deviations from test speed [...] +-2 km/h for longitudinal
  velocity"; "all experiments are performed at 70 km/h (+-2 km/h)" (4.3.3) - the largest
  deviation of any speed sample, from the start of the steering's initial steady span to the end
  of the final-value window, from the test speed: ``test_speed`` when given, else (0 km/h) the
  run's own speed entering the step (its mean over the initial steady span);
* ``initial_yaw_rate`` (0.5 deg/s): the starting condition "+-0.5 deg/s for yaw rate" - the
  initial value of the yaw rate as the pipeline takes every initial value, its mean over the
  steering's last steady interval before the step.

A gate whose signal is not mapped (``speed``, ``yaw_rate`` are optional) is not applied.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import numpy as np

from vdspec.errors import AnalysisError

P = TypeVar("P")

#: Where the limits are set (messages name the setting).
SETTING = "analysis.acceptance"


@dataclass(frozen=True)
class Measured:
    """A gate's measurement: ``magnitude`` (SI) is compared with the limit; ``detail`` says what
    it is of (e.g. the test speed and the time of the largest deviation), for the message."""

    magnitude: float
    detail: str = ""


@dataclass(frozen=True)
class Gate(Generic[P]):
    """One acceptance condition: ``magnitude <= analysis.acceptance.<key>`` must hold.

    ``measure(prepared, settings)`` -> `Measured`, or None when the condition cannot be
    applied (its signal is not mapped); ``settings`` is the whole ``analysis.acceptance``.
    ``unit``/``scale``: how values are shown (display = SI x scale)."""

    key: str
    quantity: str
    unit: str
    scale: float
    measure: Callable[[P, Mapping[str, Any]], Measured | None]


@dataclass(frozen=True)
class Failure:
    """A condition a run fails: the gate, the measured magnitude and the limit (SI)."""

    gate: Gate
    value: float
    limit: float
    detail: str = ""

    def text(self) -> str:
        g = self.gate
        limit = f"{_num(self.limit * g.scale)} {g.unit}"
        if not math.isfinite(self.value):
            return (f"{g.quantity} could not be measured{self.detail}; the limit is {limit} "
                    f"({SETTING}.{g.key})")
        return f"{g.quantity} {_num(self.value * g.scale)} {g.unit} > {limit}{self.detail} ({SETTING}.{g.key})"

    def as_dict(self) -> dict:
        """The failure in the results JSON (``runs[].rejected``): SI values and the display unit."""
        g = self.gate
        return {"condition": g.key, "setting": f"{SETTING}.{g.key}", "value": _finite(self.value),
                "limit": self.limit, "display_unit": g.unit, "display_scale": g.scale, "message": self.text()}


def _num(v: float) -> str:
    return f"{v:.3g}"


def _finite(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def limits(analysis: Mapping[str, Any]) -> Mapping[str, Any] | None:
    """The maneuver's ``analysis.acceptance`` mapping, or None when the gates are off
    (``acceptance: off``, i.e. false or null)."""
    settings = analysis.get("acceptance")
    if settings is None or settings is False or (isinstance(settings, str) and settings.strip().lower() == "off"):
        return None
    return settings if isinstance(settings, Mapping) else None


def judge(gates: Sequence[Gate[P]], prepared: P, analysis: Mapping[str, Any]) -> list[Failure]:
    """Every condition ``prepared`` fails (empty: accepted, or the gates are off)."""
    settings = limits(analysis)
    if settings is None:
        return []
    failures = []
    for gate in gates:
        found = gate.measure(prepared, settings)
        if found is None:
            continue
        limit = float(settings[gate.key])
        if not found.magnitude <= limit:  # NaN fails: the condition is not shown to hold
            failures.append(Failure(gate, float(found.magnitude), limit, found.detail))
    return failures


def rejection(failures: Sequence[Failure]) -> AnalysisError:
    """The error that leaves a rejected run out (`cut_runs`): every failed condition with its
    value and limit."""
    return AnalysisError("rejected: " + "; ".join(f.text() for f in failures),
                         hint=f"a run must meet every acceptance condition to count; the limits are "
                              f"{SETTING}.* (e.g. analysis: {{acceptance: {{{failures[0].gate.key}: ...}}}}), "
                              "acceptance: off counts every run")


# --------------------------------------------------------------------------- the step steer's gates


def _rel(prep) -> np.ndarray:
    return np.asarray(prep.run.t, float) - prep.reference_time


def _ramp_rise_time(prep, settings: Mapping[str, Any]) -> Measured | None:
    from vdspec.maneuvers.step_steer.metrics import rise_time

    u = prep.run.signals["steering_wheel_angle"]
    return Measured(float(rise_time(_rel(prep), u, prep.initial_level, prep.final_level)))


def _speed(prep, settings: Mapping[str, Any]) -> Measured | None:
    v = prep.run.signals.get("speed")
    if v is None:
        return None
    t = _rel(prep)
    v = np.asarray(v, float)
    span = prep.spans.initial
    test = float(settings["test_speed"])
    which = "the test speed"
    if not test > 0.0:
        sel = (t >= span[0]) & (t <= span[1]) & np.isfinite(v)
        if not sel.any():
            return Measured(math.nan, " (no speed sample in the initial steady span)")
        test, which = float(np.mean(v[sel])), "the run's speed entering the step"
    sel = (t >= span[0]) & (t <= prep.spans.final[1]) & np.isfinite(v)
    if not sel.any():
        return Measured(math.nan, " (no speed sample)")
    dev = v[sel] - test
    k = int(np.argmax(np.abs(dev)))
    return Measured(float(abs(dev[k])), f" from {which} {test * 3.6:.1f} km/h (speed {v[sel][k] * 3.6:.2f} km/h "
                                        f"at {t[sel][k]:.2f} s from the reference time)")


def _initial_yaw_rate(prep, settings: Mapping[str, Any]) -> Measured | None:
    r = prep.run.signals.get("yaw_rate")
    if r is None:
        return None
    t, r = _rel(prep), np.asarray(r, float)
    span = prep.spans.initial
    sel = (t >= span[0]) & (t <= span[1]) & np.isfinite(r)
    if not sel.any():
        return Measured(math.nan, " (no yaw-rate sample in the initial steady span)")
    mean = float(np.mean(r[sel]))
    return Measured(abs(mean), f" in magnitude (mean {math.degrees(mean):+.3g} deg/s over the steering's initial "
                               f"steady span {span[0]:.2f} to {span[1]:.2f} s from the reference time)")


#: The step steer's gates (seed 4.3.1 after ISO 7401; module docstring).
STEP_GATES: tuple[Gate, ...] = (
    Gate("ramp_rise_time", "steering ramp 10-90 % rise time", "s", 1.0, _ramp_rise_time),
    Gate("speed", "speed deviation", "km/h", 3.6, _speed),
    Gate("initial_yaw_rate", "initial yaw rate", "deg/s", math.degrees(1.0), _initial_yaw_rate),
)
