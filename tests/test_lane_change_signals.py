"""Double lane change: entry steady state, extrema, B/C, split, reference points, portions and
alignment (vdspec/maneuvers/lane_change/signals.py; seed 4.5.1, figs. 4.20-4.25).

Truth: steering built from one sine period per lane change, ``a1 sin(2 pi f1 (t - t1))`` and
``-a2 sin(2 pi f2 (t - t2))`` (B and C turn the same way), so that

* E1, B at t1 + 1/(4 f1), t1 + 3/(4 f1); C, E4 at t2 + 1/(4 f2), t2 + 3/(4 f2);
* the 50 % descend time (A + B)/2 after B is t1 + 11/(12 f1), the 50 % ascend time
  (A + C)/2 before C is t2 + 1/(12 f2); split = their mean;
* method (a): (A + E1)/2 at t1 + 1/(12 f1) and t2 + 1/(12 f2); method (b): the zero crossings
  t1 + 1/(2 f1) and t2 + 1/(2 f2).

Crossings are interpolated linearly: error <= dt**2 / 8 max|u''| / |u'| at the crossing,
i.e. dt**2 / 8 * w * tan(phase) (w = 2 pi f): for the 50 % points (phase 30 deg) about
dt**2 w / 14, zero at the zero crossings. Their levels come from fitted extremum values
(bias about a (w h)**4 / 280, see test_extrema), which moves a crossing by that over the slope.
The tests allow the sum of both (`Run.tol_crossing`).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vdspec.errors import AnalysisError
from vdspec.maneuvers.lane_change.signals import (
    align_one_interval,
    align_two_intervals,
    entry_state,
    lane_change_points,
    portions,
    reference_points,
)

SETTINGS = settings(max_examples=20, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


def wave(t, t0, f, a):
    """One sine period ``a sin(2 pi f (t - t0))`` on [t0, t0 + 1/f], zero elsewhere."""
    x = t - t0
    return np.where((x >= 0) & (x <= 1 / f), a * np.sin(2 * np.pi * f * x), 0.0)


def lobes(t, centres, amps, w=0.4):
    """Raised-cosine lobes of half-width w (smooth, exactly zero outside): a turn per lobe."""
    out = np.zeros(np.shape(t))
    for c, a in zip(centres, amps, strict=True):
        x = np.clip((t - c) / w, -1.0, 1.0)
        out = out + a * 0.5 * (1.0 + np.cos(np.pi * x))
    return out


class Run:
    """A constructed double lane change with its known characteristic points."""

    def __init__(self, dt=0.01, t1=2.0, f1=0.7, a1=1.2, gap=1.5, f2=0.75, a2=1.0, A=0.0,
                 tail=3.0, t0=0.0, noise=0.0, seed=0):
        self.dt, self.t1, self.f1, self.a1, self.f2, self.a2, self.A = dt, t1, f1, a1, f2, a2, A
        self.t2 = t1 + 1 / f1 + gap
        self.t = np.round(t0 + np.arange(0.0, self.t2 + 1 / f2 + tail, dt), 10)
        tr = self.t - t0
        self.u = A + wave(tr, t1, f1, a1) + wave(tr, self.t2, f2, -a2)
        if noise:
            self.u = self.u + np.random.default_rng(seed).normal(0.0, noise, self.t.size)
        T1, T2 = 1 / f1, 1 / f2
        self.extrema_t = t0 + np.array([t1 + T1 / 4, t1 + 3 * T1 / 4, self.t2 + T2 / 4,
                                        self.t2 + 3 * T2 / 4])
        self.extrema_value = A + np.array([a1, -a1, -a2, a2])
        self.t_descend = t0 + t1 + 11 * T1 / 12
        self.t_ascend = t0 + self.t2 + T2 / 12
        self.split = 0.5 * (self.t_descend + self.t_ascend)
        self.ref_a = (t0 + t1 + T1 / 12, self.t_ascend)
        self.ref_b = (t0 + t1 + T1 / 2, t0 + self.t2 + T2 / 2)
        self.t_exit = t0 + self.t2 + 11 * T2 / 12

    def tol_value(self, h=0.1):
        """Bias of a fitted extremum value: about a (w h)**4 / 280 (see test_extrema)."""
        return max(self.a1, self.a2) * (2 * np.pi * max(self.f1, self.f2) * h) ** 4 / 150

    def tol_crossing(self):
        """Linear interpolation, plus a level off by half a value error crossed at a slope of
        at least a w cos(30 deg)."""
        w = 2 * np.pi * min(self.f1, self.f2)
        slope = min(self.a1, self.a2) * w * math.cos(math.pi / 6)
        return self.dt**2 * 2 * np.pi * max(self.f1, self.f2) / 10 + self.tol_value() / slope \
            + 1e-9


@pytest.mark.parametrize("dt", [0.01, 0.005])
@pytest.mark.parametrize("A", [0.0, 0.05])
def test_points_of_sine_halves(dt, A):
    run = Run(dt=dt, A=A)
    p = lane_change_points(run.t, run.u)
    assert p.a == pytest.approx(A, abs=1e-12)
    assert p.entry.t_start == 0.0 and p.entry.t_end <= run.t1 + dt
    assert p.entry.noise == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(p.extrema_t, run.extrema_t, atol=dt / 50, rtol=0)
    np.testing.assert_allclose(p.extrema_value, run.extrema_value, atol=run.tol_value(), rtol=0)
    tol = run.tol_crossing()
    assert p.t_descend == pytest.approx(run.t_descend, abs=tol)
    assert p.t_ascend == pytest.approx(run.t_ascend, abs=tol)
    assert p.split == pytest.approx(run.split, abs=tol)
    assert p.split_rule == "50%-times"
    assert p.t_exit == pytest.approx(run.t_exit, abs=tol)
    assert p.middle_shape == "steady" and p.middle_t == ()
    s0, s1 = p.middle_steady
    assert run.t1 + 1 / run.f1 - dt <= s0 < s1 <= run.t2 + dt
    np.testing.assert_allclose(reference_points(run.t, run.u, p, "a"), run.ref_a, atol=tol,
                               rtol=0)
    np.testing.assert_allclose(reference_points(run.t, run.u, p, "b"), run.ref_b, atol=tol,
                               rtol=0)
    assert p.b == (p.extrema_t[1], p.extrema_value[1])
    assert p.c == (p.extrema_t[2], p.extrema_value[2])


def test_points_with_noise():
    run = Run(noise=0.01, seed=3)  # SNR 100 on the smaller wave
    p = lane_change_points(run.t, run.u)
    assert abs(p.a) < 4 * 0.01 / math.sqrt(100)
    assert p.entry.noise == pytest.approx(0.01, rel=0.2)
    np.testing.assert_allclose(p.extrema_t, run.extrema_t, atol=0.02, rtol=0)
    np.testing.assert_allclose(p.extrema_value, run.extrema_value, atol=0.02, rtol=0)
    # a crossing moves by noise / slope; the slope at 50 % is a w cos(30 deg), >= 4 rad/s
    assert p.split == pytest.approx(run.split, abs=0.01)
    assert p.middle_shape == "steady"
    assert p.t_exit == pytest.approx(run.t_exit, abs=0.01)


@SETTINGS
@given(shift=st.floats(-50.0, 5000.0), sub=st.floats(0.0, 1.0))
def test_split_is_invariant_to_a_time_shift(shift, sub):
    """Relabelling time moves the split by exactly the shift; moving the maneuver by a fraction
    of a sample inside the record moves it by that fraction (within the crossing tolerance)."""
    base = Run()
    p = lane_change_points(base.t, base.u)
    shifted_t = base.t + shift
    q = lane_change_points(shifted_t, base.u)
    tol = 1e-9 * max(1.0, abs(shift))
    assert q.split == pytest.approx(p.split + shift, abs=tol)
    np.testing.assert_allclose(q.extrema_t, np.array(p.extrema_t) + shift, atol=tol, rtol=0)
    assert reference_points(shifted_t, base.u, q, "b")[1] == pytest.approx(
        reference_points(base.t, base.u, p, "b")[1] + shift, abs=tol)
    later = Run(t1=2.0 + sub * base.dt)
    r = lane_change_points(later.t, later.u)
    assert r.split - p.split == pytest.approx(sub * base.dt, abs=2 * base.tol_crossing())


# ---- the three shapes of the middle portion (figs. 4.20-4.22) -------------------------------

T = np.round(np.arange(0.0, 9.0, 0.01), 10)
E1, B = (2.5, 1.0), (3.2, -1.0)


def shape_run(c_centre, extra=None, noise=0.0):
    """E1 at 2.5 s, B at 3.2 s, C at c_centre, E4 0.7 s later; smooth lobes."""
    u = lobes(T, [E1[0], B[0], c_centre, c_centre + 0.7], [1.0, -1.0, -1.0, 1.0])
    if extra is not None:
        u = u + extra
    if noise:
        u = u + np.random.default_rng(11).normal(0.0, noise, T.size)
    return u


@pytest.mark.parametrize("noise", [0.0, 0.01])
def test_steady_middle(noise):
    u = shape_run(5.8, noise=noise)  # 1.6 s of straight driving in the second lane
    p = lane_change_points(T, u)
    assert p.middle_shape == "steady" and p.middle_steady is not None
    assert 3.5 < p.middle_steady[0] < p.middle_steady[1] < 5.5
    np.testing.assert_allclose(p.extrema_t, [2.5, 3.2, 5.8, 6.5], atol=0.01)
    # symmetric lobes: the split lies half-way between B and C
    assert p.split == pytest.approx(4.5, abs=0.005) and p.split_rule == "50%-times"


@pytest.mark.parametrize("noise", [0.0, 0.01])
def test_one_extremum_in_the_middle(noise):
    u = shape_run(3.9, noise=noise)  # C's lobe starts before B's ends
    p = lane_change_points(T, u)
    assert p.middle_shape == "one-extremum"
    assert len(p.middle_t) == 1 and p.middle_t[0] == pytest.approx(3.55, abs=0.01)
    np.testing.assert_allclose(p.extrema_t, [2.5, 3.2, 3.9, 4.6], atol=0.01)
    assert p.split == pytest.approx(3.55, abs=0.005) and p.split_rule == "50%-times"
    assert p.t_descend < p.middle_t[0] < p.t_ascend


@pytest.mark.parametrize("noise", [0.0, 0.01])
def test_several_extrema_in_the_middle(noise):
    c_centre, wiggle, _ = SHAPES["several-extrema"]  # corrections in the second lane
    u = shape_run(c_centre, extra=wiggle, noise=noise)
    p = lane_change_points(T, u)
    assert p.middle_shape == "several-extrema" and p.middle_steady is None
    np.testing.assert_allclose(p.middle_t, [3.9, 4.3, 4.7], atol=0.02)
    # B and C are the wave extrema around the corrections, not the corrections themselves
    np.testing.assert_allclose(p.extrema_t, [2.5, 3.2, 5.4, 6.1], atol=0.01)
    assert p.split == pytest.approx(4.3, abs=0.01) and p.split_rule == "50%-times"


SHAPES = {
    "steady": (5.8, None, 0),
    "one-extremum": (3.9, None, 1),
    "several-extrema": (5.4, lobes(T, [3.9, 4.3, 4.7], [0.15, -0.15, 0.15], w=0.2), 3),
}


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(shape=st.sampled_from(sorted(SHAPES)), seed=st.integers(0, 2**32 - 1),
       snr=st.floats(50.0, 5000.0))
def test_noise_changes_neither_shape_nor_points(shape, seed, snr):
    """Noise up to 1/50 of the wave amplitude (SNR >= 50): the same middle shape and number of
    middle extrema, and B, C and the split where they are without noise."""
    c_centre, extra, n_mid = SHAPES[shape]
    clean = lane_change_points(T, shape_run(c_centre, extra))
    u = shape_run(c_centre, extra) + np.random.default_rng(seed).normal(0.0, 1 / snr, T.size)
    p = lane_change_points(T, u)
    assert p.middle_shape == clean.middle_shape == shape
    assert len(p.middle_t) == len(clean.middle_t) == n_mid
    np.testing.assert_allclose(p.extrema_t, clean.extrema_t, atol=0.03, rtol=0)
    # a 50 % crossing moves by about noise / slope (slope 3.9 / s here): 5 ms at SNR 50
    assert p.split == pytest.approx(clean.split, abs=0.025)


def test_middle_that_does_not_return_half_way_uses_the_middle_extremum():
    u = shape_run(3.7)  # B and C so close that the steering stays beyond 50 % in between
    p = lane_change_points(T, u)
    assert p.middle_shape == "one-extremum" and p.split_rule == "middle"
    assert math.isnan(p.t_descend) and math.isnan(p.t_ascend)
    assert p.split == pytest.approx(p.middle_t[0], abs=1e-12)
    assert p.extrema_t[1] < p.split < p.extrema_t[2]
    assert reference_points(T, u, p, "b")  # method (b) needs no 50 % crossing of A and C
    with pytest.raises(AnalysisError) as exc:
        reference_points(T, u, p, "a")
    assert "does not cross the 50 % level between A and C" in exc.value.message
    assert "use method 'b'" in exc.value.hint


def test_large_overshoot_in_the_middle_is_not_e4():
    """A correction past A in the middle (as large as a wave) is skipped: E4 follows C."""
    u = shape_run(5.8, extra=lobes(T, [4.5], [0.6], w=0.3))
    p = lane_change_points(T, u)
    np.testing.assert_allclose(p.extrema_t, [2.5, 3.2, 5.8, 6.5], atol=0.01)
    assert p.middle_shape == "one-extremum" and p.middle_t[0] == pytest.approx(4.5, abs=0.01)


def test_opposite_direction_and_pre_steer():
    """A lane change to the right (E1 < 0) with a small opposite pre-steer before E1."""
    u = -shape_run(5.8) + lobes(T, [1.9], [0.1], w=0.15)
    p = lane_change_points(T, u)
    np.testing.assert_allclose(p.extrema_t, [2.5, 3.2, 5.8, 6.5], atol=0.01)
    assert p.extrema_value[0] < 0 < p.extrema_value[1]


# ---- portions and alignment ------------------------------------------------------------------

def test_portions_share_the_split_sample():
    t = np.round(np.arange(0.0, 1.0, 0.1), 10)
    s1, s2 = portions(t, 0.5)
    assert t[s1][-1] == 0.5 and t[s2][0] == 0.5
    s1, s2 = portions(t, 0.55)
    assert t[s1][-1] == 0.5 and t[s2][0] == 0.6
    with pytest.raises(AnalysisError) as exc:
        portions(t, 0.9)
    assert "fewer than 2 samples" in exc.value.message


def runs_for_alignment():
    """Three runs: different entry length, middle length and amplitude; same wave shapes."""
    out = []
    for t1, gap, a in ((2.0, 1.5, 1.2), (2.6, 1.1, 1.1), (1.7, 2.0, 1.3)):
        run = Run(t1=t1, gap=gap, a1=a, a2=a)
        p = lane_change_points(run.t, run.u)
        out.append((run, p))
    return out


@pytest.mark.parametrize("method", ["a", "b"])
def test_two_intervals_align_each_portion(method):
    runs = runs_for_alignment()
    items = [(r.t, {"swa": r.u / r.a1}, p.split, reference_points(r.t, r.u, p, method))
             for r, p in runs]
    first, second = align_two_intervals(items, dt=0.01)
    for part in (first, second):
        m = part.signals["swa"]
        assert m.shape == (3, part.grid.size) and np.all(np.isfinite(m))
        # normalised waves of the same shape lie on top of each other (linear interpolation
        # error <= dt**2 / 8 * max|u''| = 1e-4 / 8 * (2 pi 0.75)**2)
        assert np.max(np.abs(m - m[0])) < 1e-4 / 8 * (2 * np.pi * 0.75) ** 2 * 2.5
        assert 0.0 in part.grid
    assert first.grid[-1] <= min(p.split - reference_points(r.t, r.u, p, method)[0]
                                 for r, p in runs) + 1e-9


def test_one_interval_misaligns_the_second_portion():
    """Seed fig. 4.31: one reference point for the whole run smears the second wave when the
    middle portions differ in length."""
    runs = runs_for_alignment()
    items = [(r.t, {"swa": r.u / r.a1}, reference_points(r.t, r.u, p, "a")[0]) for r, p in runs]
    whole = align_one_interval(items, dt=0.01)
    m = whole.signals["swa"]
    early = whole.grid < 1.5  # the first wave: aligned
    assert np.max(np.abs(m[:, early] - m[0, early])) < 1e-3
    assert np.max(np.abs(m - m[0])) > 0.5  # the second wave: not


def test_alignment_input_errors():
    run = Run()
    with pytest.raises(AnalysisError) as exc:
        align_two_intervals([], dt=0.01)
    assert "at least one run" in exc.value.message
    items = [(run.t, {"swa": run.u}, 3.0), (run.t, {"yaw": run.u}, 3.0)]
    with pytest.raises(AnalysisError) as exc:
        align_one_interval(items)
    assert "must carry the same signals" in exc.value.message


def test_bad_method():
    run = Run()
    p = lane_change_points(run.t, run.u)
    with pytest.raises(AnalysisError) as exc:
        reference_points(run.t, run.u, p, "c")
    assert "must be 'a' or 'b'" in exc.value.message


# ---- bad input -------------------------------------------------------------------------------

def test_run_without_entry_steady_state_starting_mid_maneuver():
    run = Run()
    keep = run.t >= 2.2  # the record starts during the first lane change
    with pytest.raises(AnalysisError) as exc:
        lane_change_points(run.t[keep], run.u[keep])
    msg = exc.value.message
    assert msg.startswith("no entry steady state")
    assert "does not start with straight driving before the first lane change" in msg
    assert "straight-line driving" in exc.value.hint


def test_run_that_never_drives_straight():
    t = np.arange(0.0, 8.0, 0.01)
    u = np.sin(2 * np.pi * 0.7 * t) + np.random.default_rng(2).normal(0.0, 0.01, t.size)
    with pytest.raises(AnalysisError) as exc:
        entry_state(t, u)
    assert exc.value.message.startswith("no entry steady state")
    assert "never" in exc.value.message


def test_single_lane_change_has_fewer_than_four_extrema():
    t = np.round(np.arange(0.0, 8.0, 0.01), 10)
    u = wave(t, 2.0, 0.7, 1.0)  # one lane change, then straight on
    with pytest.raises(AnalysisError) as exc:
        lane_change_points(t, u)
    msg = exc.value.message
    assert msg.startswith("fewer than four extrema in the steering-wheel angle")
    assert "2.36 s: 1" in msg and "3.07 s: -1" in msg  # what was found
    assert "four wave extrema" in exc.value.hint


@pytest.mark.parametrize("cut", [5.5, 6.0])  # on the way to E4; just after E4 (5.93 s)
def test_run_cut_before_the_exit(cut):
    run = Run()
    keep = run.t <= cut
    with pytest.raises(AnalysisError) as exc:
        lane_change_points(run.t[keep], run.u[keep])
    assert exc.value.message.startswith("the run ends before the exit")
    assert "exit lane" in exc.value.hint


def test_bad_wave_fraction():
    run = Run()
    with pytest.raises(AnalysisError) as exc:
        lane_change_points(run.t, run.u, wave_fraction=1.5)
    assert "wave_fraction must lie strictly between 0 and 1" in exc.value.message
