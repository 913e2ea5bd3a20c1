"""Property tests (hypothesis) of the processing chain: step levels -> reference time ->
alignment -> metrics, and of the Student-t interval.

Tolerances are tied to the sample time dt:

* Aligning resamples by linear interpolation, so an aligned sample is off by at most
  e = dt**2/8 * max|z''|; a metric's own linear interpolation between aligned samples adds the
  same again, so a crossing time moves by at most dt**2/4 * max|z''| / min|z'| per run, and two
  runs differ by at most twice that.
* Both runs are aligned on grids of step dt, so each aligned run sees one fixed sample phase
  theta: its samples are those of z + c z'' with c = -theta (1 - theta) dt**2 / 2 (|c| <=
  dt**2/8) up to O(dt**3). That shifts the peak by |c z'''/z''| <= dt**2/8 |z'''/z''| and its
  value by |c z''| <= dt**2/8 |z''|; the parabola itself adds dt**2/6 |z'''/z''| and
  dt**3/16 |z'''| (see test_step_metrics). Higher orders are allowed a factor (1 + wn dt).
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from vdspec.maneuvers.step_steer.metrics import METRICS, steady_state_gain
from vdspec.maneuvers.step_steer.signals import (
    reference_time,
    steady_value_after,
    steady_value_before,
    step_levels,
)
from vdspec.signals import align, common_grid
from vdspec.stats import t_interval

SETTINGS = settings(max_examples=25, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])
DT = 0.01
SWA = math.radians(40)
TIMES = ("response_time", "rise_time", "delay_time", "peak_time", "settling_time")
RATIOS = ("overshoot_ratio",)


class SecondOrder:
    """z(t) = 1 - exp(-zeta wn t) sin(wd t + phi) / sqrt(1 - zeta^2) and its derivatives."""

    def __init__(self, zeta, wn):
        self.zeta, self.wn = zeta, wn
        self.beta = math.sqrt(1 - zeta**2)
        self.wd = wn * self.beta
        self.s = complex(-zeta * wn, self.wd)
        self.phi = math.acos(zeta)

    def z(self, t, n=0):
        t = np.asarray(t, dtype=float)
        osc = np.imag(self.s**n * np.exp(self.s * t + 1j * self.phi)) / self.beta
        return np.where(t >= 0, (1.0 if n == 0 else 0.0) - osc, 0.0)

    def deviation(self, k):
        """|z - 1| at the k-th extremum t_k = k pi / wd."""
        return math.exp(-self.zeta * self.wn * k * math.pi / self.wd)

    def crossing_tol(self, level, t_lo, t_hi):
        """Bound on how far the crossing of ``level`` on [t_lo, t_hi] (z monotone there) can
        move between two aligned runs: 2 * dt**2/4 * max|z''| / min|z'|, both taken within
        2 dt of the crossing (the aligned samples bracketing it interpolate original samples up
        to one more dt away)."""
        tc = brentq(lambda x: float(self.z(x)) - level, t_lo + 1e-12, t_hi, xtol=1e-14)
        x = np.linspace(tc - 2 * DT, tc + 2 * DT, 4001)
        m1 = float(np.min(np.abs(self.z(x, 1))))
        m2 = float(np.max(np.abs(self.z(x, 2))))
        return 2 * DT**2 / 4 * m2 / m1 + 1e-12


def run(sys, tau, amplitude=SWA, gain=0.28, y0=0.0, u0=0.0, noise=0.0, seed=0, dt=DT):
    """Synthetic step-steer run: steady 2 s, ramp 0.1 s at 2 + tau, output from the 50 % point."""
    t = np.arange(0.0, 9.0, dt)
    t0 = 2.0 + tau
    u = u0 + amplitude * np.clip((t - t0) / 0.1, 0.0, 1.0)
    y = y0 + gain * amplitude * sys.z(t - (t0 + 0.05))
    if noise:
        rng = np.random.default_rng(seed)
        u = u + rng.normal(0, math.radians(0.2), t.size)
        y = y + rng.normal(0, noise, t.size)
    return t, u, y


def metrics(t, y, y0, yss):
    return {name: m.func(t, y, y0, yss, **m.options)
            for name, m in METRICS.items() if m.kind == "response"}


zetas = st.floats(0.3, 0.8)
wns = st.floats(5.0, 12.0)
taus = st.floats(0.0, 1.0)


@SETTINGS
@given(zeta=zetas, wn=wns, tau=taus)
def test_metrics_invariant_to_time_shift_after_alignment(zeta, wn, tau):
    sys = SecondOrder(zeta, wn)
    band = METRICS["settling_time"].options["band"]
    m2 = wn**2 / sys.beta  # |z''| <= wn^2 / beta everywhere
    e = DT**2 / 8 * m2
    # settling is discontinuous when an extremum grazes the band; keep the last excursion
    # outside the band several samples wide and the next extremum clearly inside
    k = 0
    while sys.deviation(k + 1) > band:
        k += 1
    assume(sys.deviation(k + 1) < band - 4 * e)
    if k > 0:
        assume(2 * math.acos(band / sys.deviation(k)) / sys.wd > 4 * DT)

    records, outs = [], []
    for shift in (0.0, tau):
        t, u, y = run(sys, shift)
        levels = step_levels(t, u)
        tr = reference_time(t, u, levels)
        # the 50 % point of a linear ramp is interpolated exactly
        assert abs(tr - (2.05 + shift)) < 1e-9
        records.append((t, tr))
        outs.append((t, y, tr))
    grid = common_grid(records, DT)
    yss = 0.28 * SWA
    got = [metrics(grid, align(t, y, tr, grid), 0.0, yss) for t, y, tr in outs]

    tp = math.pi / sys.wd
    higher = 1 + wn * DT
    tol = {level: sys.crossing_tol(level, 0, tp) for level in (0.1, 0.5, 0.9)}
    assert abs(got[0]["response_time"] - got[1]["response_time"]) <= tol[0.9]
    assert abs(got[0]["delay_time"] - got[1]["delay_time"]) <= tol[0.5]
    assert abs(got[0]["rise_time"] - got[1]["rise_time"]) <= tol[0.1] + tol[0.9]
    # settling: exit through 1 -/+ band on the monotone stretch after extremum k
    edge = 1 - band if k % 2 == 0 else 1 + band
    tol_s = sys.crossing_tol(edge, k * math.pi / sys.wd, (k + 1) * math.pi / sys.wd)
    assert abs(got[0]["settling_time"] - got[1]["settling_time"]) <= tol_s
    # peak: see module docstring
    z2, z3 = abs(float(sys.z(tp, 2))), abs(float(sys.z(tp, 3)))
    tol_tp = 2 * DT**2 * z3 / z2 * (1 / 8 + 1 / 6) * higher
    tol_zp = 2 * (DT**2 / 8 * z2 + DT**3 / 16 * z3) * higher
    assert abs(got[0]["peak_time"] - got[1]["peak_time"]) <= tol_tp
    assert abs(got[0]["overshoot_ratio"] - got[1]["overshoot_ratio"]) <= tol_zp
    assert abs(got[0]["peak_value"] - got[1]["peak_value"]) <= yss * tol_zp


@SETTINGS
@given(scale=st.floats(0.01, 100.0), seed=st.integers(0, 2**16), zeta=zetas, wn=wns)
def test_gain_invariant_to_common_amplitude_scaling(scale, seed, zeta, wn):
    sys = SecondOrder(zeta, wn)
    t, u, y = run(sys, 0.3, u0=0.01, y0=0.003, noise=0.002, seed=seed)

    def gain(u, y):
        levels = step_levels(t, u)
        y0 = steady_value_before(t, y, reference_time(t, u, levels))
        yss = steady_value_after(t, y, levels.final_start)
        return steady_state_gain(y0, yss, levels.initial, levels.final)

    g = gain(u, y)
    assert math.isclose(gain(scale * u, scale * y), g, rel_tol=1e-9)
    assg = steady_state_gain(0.003, 0.1, 0.01, 0.7)
    assert math.isclose(steady_state_gain(scale * 0.003, scale * 0.1, scale * 0.01, scale * 0.7),
                        assg, rel_tol=1e-12)


@SETTINGS
@given(scale=st.floats(1e-3, 1e3), y0=st.floats(-1.0, 1.0), zeta=zetas, wn=wns,
       offset=st.floats(0.0, 1.0), noise_seed=st.integers(0, 2**16))
def test_times_invariant_to_output_scaling(scale, y0, zeta, wn, offset, noise_seed):
    sys = SecondOrder(zeta, wn)
    t = np.arange(-0.5, 6.0, DT) + offset * DT
    amp = 0.3
    y = y0 + amp * sys.z(t) + np.random.default_rng(noise_seed).normal(0, 0.003, t.size)
    base = metrics(t, y, y0, y0 + amp)
    scaled = metrics(t, scale * y, scale * y0, scale * (y0 + amp))
    for name in TIMES + RATIOS:
        a, b = base[name], scaled[name]
        assert (math.isnan(a) and math.isnan(b)) or math.isclose(a, b, rel_tol=1e-9,
                                                                 abs_tol=1e-12), name
    if not math.isnan(base["peak_value"]):
        assert math.isclose(scaled["peak_value"], scale * base["peak_value"], rel_tol=1e-9)


@SETTINGS
@given(zeta=zetas, wn=wns, tau=taus, seed=st.integers(0, 2**16))
def test_step_direction_does_not_change_times_and_ratios(zeta, wn, tau, seed):
    sys = SecondOrder(zeta, wn)
    t, u, y = run(sys, tau, noise=0.002, seed=seed)

    def chain(u, y):
        levels = step_levels(t, u)
        tr = reference_time(t, u, levels)
        y0 = steady_value_before(t, y, tr)
        yss = steady_value_after(t, y, levels.final_start)
        grid = common_grid([(t, tr)], DT)
        out = metrics(grid, align(t, y, tr, grid), y0, yss)
        out["gain"] = steady_state_gain(y0, yss, levels.initial, levels.final)
        return tr, out

    tr, left = chain(u, y)
    tr_r, right = chain(-u, -y)  # the mirrored (right-hand) maneuver
    assert tr_r == tr
    for name in TIMES + RATIOS + ("gain",):
        a, b = left[name], right[name]
        assert (math.isnan(a) and math.isnan(b)) or a == b, name
    a, b = right["peak_value"], -left["peak_value"]
    assert (math.isnan(a) and math.isnan(b)) or a == b


@settings(max_examples=40, deadline=None, derandomize=True)
@given(confidence=st.floats(0.5, 0.999), std=st.floats(1e-3, 1e3), mean=st.floats(-1e3, 1e3),
       seed=st.integers(0, 2**16))
def test_half_width_narrows_as_runs_are_added(confidence, std, mean, seed):
    # Runs drawn from one seeded population, each prefix rescaled to the same sample std: the
    # half width t.ppf((1+c)/2, n-1) * s / sqrt(n) then shrinks strictly with every added run.
    draws = np.random.default_rng(seed).normal(size=30)
    widths = []
    for n in range(2, 31):
        x = draws[:n]
        assume(x.std(ddof=1) > 1e-6)
        x = mean + std * (x - x.mean()) / x.std(ddof=1)
        iv = t_interval(x, confidence)
        assert math.isclose(iv.std, std, rel_tol=1e-9)
        widths.append(iv.half_width)
    assert all(b < a for a, b in zip(widths, widths[1:], strict=False))
