"""Physical plausibility of the measured runs of one maneuver (issue 10, item 4): unit and scale
mistakes that the numbers alone do not show. Each finding is a warning with its numbers, given
by `vdspec check` (and so carried into the results' ``warnings`` and the report).

* **Kinematics.** In a turn ``a_y = v (r + dbeta/dt)``; where the yaw rate is large and changes
  slowly the side-slip rate is small, so ``k = a_y / (v r)`` is about 1 there (measured: 0.9-1.1
  on the bundled step steers, lane changes and circles; roll adds ``g sin(phi)``, a few %). The
  median of ``k`` over those samples far from 1 (outside ``KINEMATIC_BAND``) names the factor it
  is nearest to: 57.3 (deg/rad), 3.6 (km/h vs m/s), 9.81 (g vs m/s^2), 1000 (milli).
* **Out of family.** Per run the ratios of the outputs' to the steering's amplitude (yaw rate
  and lateral acceleration per steering-wheel angle: the maneuver's gains, similar for repeated
  runs of one maneuver, also over a sine-with-dwell's amplitudes) and ``k``: a run whose ratio
  differs from the median of the runs by more than ``FAMILY_FACTOR`` is out of family, named
  with the factor (one run's steering 57 times too small: rad data declared deg).
* **Steering ratio.** With both the steering-wheel and the road-wheel angle, their ratio where
  the wheels are turned (``|delta| >= 30 %`` of its largest) is a car's overall steering ratio,
  ``STEERING_RATIO`` (8-30; 12-20 on passenger cars): a median outside it is a warning, naming a
  unit mistake when the ratio times or divided by one of the factors lands inside (0.28: the
  road-wheel angle in deg, the steering-wheel angle in rad). The ratio also joins the
  out-of-family test.
* **Recorded units.** An MDF file records each channel's unit; one of the mapping's dimension but
  another factor (rad/s recorded, deg/s mapped) reads every value off by that factor: a warning
  naming the run, the channel's signal, both units and the factor (another dimension is an
  error of the reader, ``vdspec.data.runs``).
* **Sign convention.** The steering-wheel angle and the yaw rate have the same sign in a turn
  (ISO 8855: left is positive for both); a run where they are mostly opposite is flagged.

Silent on the bundled examples (tests/test_plausibility.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

#: the median a_y / (v r) on quasi-steady samples outside this band is a warning
KINEMATIC_BAND = (0.6, 1.6)
#: a run whose gain-like ratio differs from the runs' median by more than this factor is out of family
FAMILY_FACTOR = 3.0
#: the overall steering ratio (steering-wheel / road-wheel angle) of a road vehicle
STEERING_RATIO = (8.0, 30.0)
#: the factors a unit mistake makes, and what they suggest
FACTORS = ((180 / math.pi, "deg and rad mixed up"), (3.6, "km/h and m/s mixed up"),
           (9.80665, "g and m/s^2 mixed up"), (1000.0, "a milli- prefix (ms, mrad, mm) missing or extra"))

YAW, AY, SPEED, SWA, RWA = "yaw_rate", "lateral_acceleration", "speed", "steering_wheel_angle", "road_wheel_angle"


#: the factors of FACTORS an angle's unit can be off by
ANGLE_FACTORS = (180 / math.pi, 1000.0)


def likely_mistake(factor: float, angles: bool = False) -> str:
    """The unit mistake a scale factor points to (within 15 %), or ''; ``angles``: only the
    mistakes an angle's unit can make (a ratio of two angles)."""
    if not (math.isfinite(factor) and factor > 0):
        return ""
    up = max(factor, 1 / factor)
    for f, what in FACTORS:
        if angles and f not in ANGLE_FACTORS:
            continue
        if abs(math.log(up / f)) < math.log(1.15):
            return f"{what} (a factor of {f:.4g})"
    return ""


def _unit_factor_text(run, signal: str, recorded: str, mapped: str) -> str:
    from vdspec.units import parse_unit

    factor = parse_unit(mapped).scale / parse_unit(recorded).scale  # read / what the file means
    return (f"run {run.name}: the file records {signal} in {recorded!r}, the mapping reads it as {mapped!r}: "
            f"every value is taken {max(factor, 1 / factor):.4g} times {'larger' if factor > 1 else 'smaller'} "
            "than the file says")


def _amplitude(y: np.ndarray) -> float:
    """A robust size of a signal: the 95th percentile of |y| (steering, yaw rate and lateral
    acceleration are zero in straight driving; a constant steering angle keeps its size)."""
    return float(np.percentile(np.abs(y), 95)) if y.size else math.nan


def kinematic_ratio(t: np.ndarray, signals: dict[str, np.ndarray]) -> float | None:
    """Median of a_y / (v r) where the yaw rate is large and slowly changing (module doc); None
    without the three signals or without 0.5 s of such samples."""
    if not all(s in signals for s in (YAW, AY, SPEED)) or t.size < 3:
        return None
    r, ay, v = signals[YAW], signals[AY], signals[SPEED]
    dt = float(t[1] - t[0])
    vr = v * r
    big = np.abs(vr) >= 0.3 * np.max(np.abs(vr)) if vr.size else np.zeros(0, bool)
    slow = np.abs(np.gradient(r, dt)) <= 1.0 * np.abs(r)  # the yaw rate changes by < 100 %/s
    sel = big & slow & (np.abs(vr) > 1e-6) & (np.abs(v) > 1.0)
    if np.count_nonzero(sel) * dt < 0.5:
        return None
    return float(np.median(ay[sel] / vr[sel]))


def steering_ratio(signals: dict[str, np.ndarray]) -> float | None:
    """Median of steering-wheel / road-wheel angle where the road wheels are turned by at least
    30 % of their largest angle (module doc); None without both angles or a turn."""
    if SWA not in signals or RWA not in signals:
        return None
    u, d = signals[SWA], signals[RWA]
    top = float(np.max(np.abs(d))) if d.size else 0.0
    sel = (np.abs(d) >= 0.3 * top) & (np.abs(d) > 0.0)
    if top <= 0.0 or np.count_nonzero(sel) < 3:
        return None
    return float(np.median(u[sel] / d[sel]))


def _ratio_mistake(ratio: float) -> str:
    """The unit mistake that would bring a steering ratio outside `STEERING_RATIO` inside it."""
    lo, hi = STEERING_RATIO
    for f, what in FACTORS:
        if f not in ANGLE_FACTORS:
            continue
        if lo <= ratio * f <= hi or lo <= ratio / f <= hi:
            return f"{what} (a factor of {f:.4g})"
    return ""


def _ratios(run) -> dict[str, float]:
    s = run.signals
    out: dict[str, float] = {}
    swa = _amplitude(s[SWA]) if SWA in s else math.nan
    for name in (YAW, AY):
        if name in s and swa > 0:
            out[f"{name.replace('_', ' ')} / steering-wheel angle"] = _amplitude(s[name]) / swa
    k = kinematic_ratio(run.t, s)
    if k is not None:
        out["a_y / (v r)"] = k
    i = steering_ratio(s)
    if i is not None:
        out["steering ratio"] = i
    return out


def plausibility_warnings(runs: Sequence) -> list[tuple[Any, str, str]]:
    """``(run, message, hint)`` for every finding of the module doc, in run order."""
    found: list[tuple[Any, str, str]] = []
    ratios = [_ratios(run) for run in runs]
    for run, mine in zip(runs, ratios, strict=True):
        for signal, (recorded, mapped) in getattr(run, "recorded_units", {}).items():
            found.append((run, _unit_factor_text(run, signal, recorded, mapped),
                          f"if the file is right, map {signal} with unit: {recorded}"))
        k = mine.get("a_y / (v r)")
        if k is not None and not KINEMATIC_BAND[0] <= abs(k) <= KINEMATIC_BAND[1]:
            why = likely_mistake(abs(k))
            found.append((run, f"run {run.name}: the lateral acceleration is {abs(k):.3g} times speed x yaw rate "
                               f"where the car turns steadily (about 1 expected: a_y = v r)"
                               + (f"; {why}?" if why else ""),
                          "check the units of yaw_rate, lateral_acceleration and speed in the channel mapping"))
        i = mine.get("steering ratio")
        if i is not None and not STEERING_RATIO[0] <= abs(i) <= STEERING_RATIO[1]:
            why = _ratio_mistake(abs(i))
            found.append((run, f"run {run.name}: the steering-wheel angle is {abs(i):.3g} times the road-wheel angle "
                               f"where the wheels are turned ({STEERING_RATIO[0]:g}-{STEERING_RATIO[1]:g} expected: a "
                               "car's steering ratio)" + (f"; {why}?" if why else ""),
                          "check the units of steering_wheel_angle and road_wheel_angle in the channel mapping"))
        if SWA in run.signals and YAW in run.signals:
            u, r = run.signals[SWA], run.signals[YAW]
            turning = np.abs(r) > 0.3 * np.max(np.abs(r)) if r.size else np.zeros(0, bool)
            if np.count_nonzero(turning) and np.mean(np.sign(u[turning]) == np.sign(r[turning])) < 0.2:
                found.append((run, f"run {run.name}: the steering-wheel angle and the yaw rate have opposite signs "
                                   "where the car turns (ISO 8855: both positive to the left)",
                              "flip the sign of one of them in the mapping (scale: -1)"))
    if len(runs) >= 3:
        for key in dict.fromkeys(k for r in ratios for k in r):
            values = np.array([r.get(key, math.nan) for r in ratios])
            ok = np.isfinite(values) & (values != 0)
            if np.count_nonzero(ok) < 3:
                continue
            median = float(np.median(np.abs(values[ok])))
            for run, value in zip(runs, values, strict=True):
                if not (math.isfinite(value) and value != 0 and median > 0):
                    continue
                factor = abs(value) / median
                if max(factor, 1 / factor) > FAMILY_FACTOR:
                    why = likely_mistake(factor, angles=key == "steering ratio")
                    found.append((run, f"run {run.name} is out of family: its {key} is {factor:.3g} times the "
                                       f"median of the {np.count_nonzero(ok)} runs" + (f"; {why}?" if why else ""),
                                  "check this run's units and channels against the others'; a run that is "
                                  "really different belongs to another maneuver"))
    return found
