"""Frequency-response estimation (vdspec.signals.spectral) against the closed-form transfer
functions of a linear single-track model (seed 4.4.2; vdspec/maneuvers/sine_sweep/README.md).

Truth and tolerances, derived rather than tuned:

* Closed form (states beta, r; input hand-wheel angle delta_H, road-wheel angle delta_H / i):
      m vx (beta' + r) = Fyf + Fyr,    Iz r' = lf Fyf - lr Fyr,
      Fyf = cf (delta - beta - lf r / vx),    Fyr = cr (-beta + lr r / vx)
  give, with L = lf + lr,
      det(s)   = s^2 + s [(cf + cr)/(m vx) + (cf lf^2 + cr lr^2)/(Iz vx)]
                 + [cf cr L^2 + m vx^2 (cr lr - cf lf)] / (m Iz vx^2)
      r/delta_H    = cf / (Iz i) * (lf s + cr L / (m vx)) / det(s)
      beta/delta_H = [cf/(m vx i) s + (cf lf^2 + cr lr^2) cf / (Iz m vx^2 i)
                      + ((cr lr - cf lf)/(m vx^2) - 1) cf lf / (Iz i)] / det(s)
      ay/delta_H   = vx (s beta/delta_H + r/delta_H).
* The test data come from lsim with linear interpolation of the 100 Hz input (first-order
  hold, FOH). Their exact sampled-data transfer function H_d is the FOH equivalent
  (cont2discrete 'foh'; lsim equals dlsim of it to 1e-14). The hold attenuates the dynamic
  part by sinc^2(f dt): |H_d / H_c - 1| <= (pi f dt)^2 / 3 (1 + |D| / |H_c|) (D the direct
  feed-through of ay; 10 % more for higher orders and aliases), 0.13 % at 2 Hz. This is a
  property of the test signal, not of vdspec.
* FFT ratio, leakage bound: with w~ the window on the cut run and 0 elsewhere,
  Y_w - H_d U_w = -DFT((1 - w~) y) + H_d DFT((1 - w~) u), so exactly (triangle inequality)
      |H_est / H_d - 1| <= (sum |(1 - w~) y| + |H_d| sum |(1 - w~) u|) / (|H_d| |U_w|).
  It bounds what the window flanks and the cut take away; zero padding adds nothing (it only
  samples the same DTFT more densely).
* Sensor noise n (std sigma): N_w = DFT(w n) is complex Gaussian with E|N_w|^2 = sigma^2
  sum w^2, P(|N_w| > 4 rms) = exp(-16); errors in both channels add as
  sqrt(sigma_y^2 + |H|^2 sigma_u^2).
* H1 (Welch, Hann segments of T = nperseg dt): the expected spectra are smoothed by |W|^2,
  whose second moment is 1 / (3 T^2), so the bias is |H''| / (6 T^2) + |H'| |S'/S| / (3 T^2)
  at leading order (S the input spectrum); the random error of gain (relative) and phase (rad)
  is eps = sqrt(1 - g^2) / (|g| sqrt(2 n_d)) (Bendat & Piersol) with n_d segments; allowed
  5 eps. The coherence of a noise-free system is 1 - |H'|^2 / (3 T^2 |H|^2) at leading order
  (leakage of the segment window); allowed 5 times that deficit.
Gain and phase are compared only inside the excited band (0.2-2 Hz for the sweep).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import signal, stats

from vdspec.errors import AnalysisError
from vdspec.signals.spectral import (
    average_transfer,
    coherence,
    common_length,
    composite_hann,
    cut_run,
    effective_span,
    gain_phase_intervals,
    h1_estimate,
    sweep_window,
    transfer_function,
    transfer_functions,
    unwrapped_phase,
    usable_band,
    zero_pad,
)

SETTINGS = settings(max_examples=25, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])

P = dict(m=1226.0, Iz=1539.0, lf=0.917, lr=1.475, cf=162537.0, cr=101072.0, i=18.0,
         vx=80 / 3.6)
DT = 0.01
AMP = math.radians(35.0)  # seed 4.4.3: 35 deg for 4 m/s^2 at 80 km/h
F0, F1, T_SWEEP = 0.2, 2.0, 30.0
LEAD = 3.0  # s of straight-ahead driving before the sweep
BAND = (0.2, 2.0)


# --------------------------------------------------------------------------- the model

def state_space(p=P):
    """x = [beta, r], u = [delta_H]; y = [r, ay]."""
    m, Iz, lf, lr, cf, cr, i, vx = (p[k] for k in ("m", "Iz", "lf", "lr", "cf", "cr", "i", "vx"))
    A = np.array([[-(cf + cr) / (m * vx), (cr * lr - cf * lf) / (m * vx**2) - 1.0],
                  [(cr * lr - cf * lf) / Iz, -(cf * lf**2 + cr * lr**2) / (Iz * vx)]])
    B = np.array([[cf / (m * vx)], [cf * lf / Iz]]) / i
    C = np.array([[0.0, 1.0], vx * A[0] + np.array([0.0, vx])])
    D = np.array([[0.0], [vx * B[0, 0]]])
    return A, B, C, D


def closed_form(f, p=P):
    """(r/delta_H, ay/delta_H) at f Hz, from the hand derivation in the module docstring."""
    m, Iz, lf, lr, cf, cr, i, vx = (p[k] for k in ("m", "Iz", "lf", "lr", "cf", "cr", "i", "vx"))
    s = 2j * np.pi * np.asarray(f, dtype=float)
    L = lf + lr
    det = (s**2 + s * ((cf + cr) / (m * vx) + (cf * lf**2 + cr * lr**2) / (Iz * vx))
           + (cf * cr * L**2 + m * vx**2 * (cr * lr - cf * lf)) / (m * Iz * vx**2))
    n_r = cf / (Iz * i) * (lf * s + cr * L / (m * vx))
    n_b = (cf / (m * vx * i) * s + (cf * lf**2 + cr * lr**2) * cf / (Iz * m * vx**2 * i)
           + ((cr * lr - cf * lf) / (m * vx**2) - 1.0) * cf * lf / (Iz * i))
    return n_r / det, vx * (s * n_b + n_r) / det


def sampled_truth(f, dt=DT):
    """Exact transfer functions (r, ay) of the FOH-sampled model that lsim(interp=True) is."""
    Ad, Bd, Cd, Dd, _ = signal.cont2discrete(state_space(), dt, method="foh")
    z = np.exp(2j * np.pi * np.asarray(f) * dt)
    H = np.array([(Cd @ np.linalg.solve(zz * np.eye(2) - Ad, Bd) + Dd).ravel() for zz in z])
    return H[:, 0], H[:, 1]


def simulate(t, u):
    _, y, _ = signal.lsim(state_space(), u, t - t[0], interp=True)
    return y[:, 0], y[:, 1]


def sweep_end() -> float:
    """Duration of the sweep cut at its last zero crossing before T_SWEEP."""
    k = math.log(F1 / F0)
    c = 2 * math.pi * F0 * T_SWEEP / k
    lobes = math.floor(c * (math.exp(k) - 1) / math.pi)
    return T_SWEEP / k * math.log(lobes * math.pi / c + 1.0)


def sweep_input(t, amp=AMP):
    """Log sine sweep 0.2 -> 2 Hz starting at LEAD s, ending at its last zero crossing."""
    k = math.log(F1 / F0)
    tau = np.asarray(t) - LEAD
    phase = 2 * math.pi * F0 * T_SWEEP / k * (np.exp(np.clip(tau, 0, None) * k / T_SWEEP) - 1)
    return np.where((tau >= 0) & (tau <= sweep_end()), amp * np.sin(phase), 0.0)


@pytest.fixture(scope="module")
def sweep():
    t = np.arange(round((LEAD + T_SWEEP + 3.0) / DT) + 1) * DT
    u = sweep_input(t)
    r, ay = simulate(t, u)
    return t, u, {"r": r, "ay": ay}


OUT = {"r": 0, "ay": 1}


def sampling_tol(f, out):
    """Bound of |H_d / H_c - 1| from the first-order hold (module docstring); 10 % more for
    the next order and the aliases (the hold's sinc^2 at f + m/dt, m != 0)."""
    hc = closed_form(f)[OUT[out]]
    d = state_space()[3][OUT[out], 0]
    return 1.1 * (np.pi * f * DT) ** 2 / 3 * (1 + abs(d) / np.abs(hc)) + 1e-9


def leakage_tol(t, u, y, t_cut, w, n_fft, hd, sel):
    """Exact bound of |H_est / H_d - 1| from window and cut (module docstring), at the bins
    ``sel`` of the n_fft grid (hd given there)."""
    i0 = int(round((t_cut[0] - t[0]) / DT))
    assert 0 <= i0 and i0 + t_cut.size <= t.size, "the cut must lie inside the simulated record"
    wt = np.zeros(t.size)
    wt[i0:i0 + t_cut.size] = w
    lost_y = np.sum(np.abs((1 - wt) * y))
    lost_u = np.sum(np.abs((1 - wt) * u))
    uw = np.abs(np.fft.rfft(zero_pad(u[i0:i0 + t_cut.size] * w, n_fft)))[sel]
    return (lost_y + np.abs(hd) * lost_u) / (np.abs(hd) * uw)


def in_band(f, band=BAND):
    return (f >= band[0]) & (f <= band[1])


# --------------------------------------------------------------------------- closed form

def test_closed_form_equals_the_state_space_model():
    f = np.linspace(0.01, 5.0, 200)
    A, B, C, D = state_space()
    hs = np.array([(C @ np.linalg.solve(2j * np.pi * x * np.eye(2) - A, B) + D).ravel()
                   for x in f])
    for k, h in enumerate(closed_form(f)):
        np.testing.assert_allclose(h, hs[:, k], rtol=1e-10)
    # steady state: r/delta = vx / (L (1 + K vx^2)) / i, ay = vx r
    L = P["lf"] + P["lr"]
    K = P["m"] / L**2 * (P["lr"] / P["cf"] - P["lf"] / P["cr"])
    r0 = P["vx"] / (L * (1 + K * P["vx"] ** 2)) / P["i"]
    r, ay = closed_form(np.array([0.0]))
    assert r[0].real == pytest.approx(r0, rel=1e-12)
    assert ay[0].real == pytest.approx(P["vx"] * r0, rel=1e-12)


def test_the_sampled_simulation_is_within_the_hold_bound_of_the_closed_form():
    f = np.linspace(0.05, 2.5, 100)
    for out in OUT:
        hd, hc = sampled_truth(f)[OUT[out]], closed_form(f)[OUT[out]]
        assert np.all(np.abs(hd / hc - 1) <= sampling_tol(f, out))


# --------------------------------------------------------------------------- effective span

def test_effective_span_of_a_sweep(sweep):
    t, u, _ = sweep
    t0, t1 = effective_span(t, u)
    assert t0 == pytest.approx(LEAD, abs=1e-12)  # u is exactly 0 at the start sample
    assert LEAD + sweep_end() <= t1 <= LEAD + sweep_end() + DT  # first zero sample after it


def test_effective_span_ignores_noise_lobes_and_partial_lobes():
    rng = np.random.default_rng(3)
    t = np.arange(0, 20, DT)
    u = np.where((t > 2.05) & (t < 17.05), AMP * np.sin(2 * np.pi * 0.4 * (t - 2.05)), 0.0)
    u_noisy = u + rng.normal(0, math.radians(0.5), t.size)
    t0, t1 = effective_span(t, u_noisy)
    # noise shifts a crossing by about sigma / |u'| = 0.5 / (35 * 2 pi 0.4) s ~ 6 ms
    assert t0 == pytest.approx(2.05, abs=3 * DT) and t1 == pytest.approx(17.05, abs=3 * DT)
    # a record starting inside a lobe: that lobe has no crossing before it and is skipped
    sel = t >= 2.5
    t0, _ = effective_span(t[sel], u[sel])
    assert t0 == pytest.approx(2.05 + 1.25, abs=DT)


def test_effective_span_without_zero_crossing_names_what_it_found():
    t = np.arange(0, 10, DT)
    u = 0.2 + 0.1 * np.sin(2 * np.pi * 0.5 * t)
    with pytest.raises(AnalysisError, match=r"never crosses zero: it stays between 0\.1 and 0\.3"
                       ) as err:
        effective_span(t, u)
    assert "offset" in err.value.hint
    with pytest.raises(AnalysisError, match="crosses zero only once"):
        effective_span(t, np.linspace(-1, 1, t.size))


# --------------------------------------------------------------------------- window, padding

@pytest.mark.parametrize("n", [50, 401, 3202])
@pytest.mark.parametrize("segments", [1, 2, 7, 31])
def test_composite_hann_is_the_overlap_add_of_half_overlapping_hann_windows(n, segments):
    w = composite_hann(n, segments)
    np.testing.assert_allclose(w, signal.windows.tukey(n, 2 / (segments + 1)), atol=1e-12)
    if segments == 1:
        np.testing.assert_allclose(w, signal.windows.hann(n, sym=True), atol=1e-12)
    h = (n - 1) / (segments + 1)
    flat = (np.arange(n) >= h) & (np.arange(n) <= n - 1 - h)
    np.testing.assert_allclose(w[flat], 1.0, atol=1e-12)  # sin^2 + cos^2
    assert w[0] == pytest.approx(0, abs=1e-15) and w[-1] == pytest.approx(0, abs=1e-15)


def test_sweep_window_is_flat_over_the_span_and_tapers_in_the_margins(sweep):
    t, u, out = sweep
    span = effective_span(t, u)
    t_cut, (u_cut,) = cut_run(t, span, u, margin=1.0)
    assert t_cut[0] == pytest.approx(span[0] - 1.0) and t_cut[-1] >= span[1] + 1.0 - 1e-9
    w = sweep_window(t_cut, span)
    inside = (t_cut >= span[0] - 0.5 + DT) & (t_cut <= span[1] + 0.5 - DT)
    np.testing.assert_allclose(w[inside], 1.0, atol=1e-12)
    assert w[0] == 0 and w[-1] == pytest.approx(0, abs=1e-12)
    np.testing.assert_array_equal(w, sweep_window(t_cut, u=u_cut))
    with pytest.raises(AnalysisError, match="no margin around its effective span"):
        sweep_window(*cut_run(t, span, u, margin=0.0)[:1], span=span)


def test_cut_run_pads_zeros_beyond_the_record():
    t = np.arange(0, 5, DT)
    y = np.ones(t.size)
    t_cut, (y_cut,) = cut_run(t, (0.5, 4.5), y, margin=1.0)
    assert t_cut.size == round(6.0 / DT) + 1
    assert y_cut[:50].sum() == 0 and y_cut[50] == 1 and y_cut[-1] == 0


def test_zero_pad():
    np.testing.assert_array_equal(zero_pad([1.0, 2.0], 4), [1, 2, 0, 0])
    with pytest.raises(AnalysisError, match="cannot zero-pad 3 samples to n=2"):
        zero_pad([1.0, 2.0, 3.0], 2)


# --------------------------------------------------------------------------- FFT ratio (sweep)

@pytest.mark.parametrize("out", ["r", "ay"])
@pytest.mark.parametrize("window", [None, "sweep"])
@pytest.mark.parametrize("n_fft", [None, 4096, 16384])
def test_fft_ratio_of_a_sweep_matches_the_closed_form(sweep, out, window, n_fft):
    t, u, ys = sweep
    span = effective_span(t, u)
    t_cut, (u_cut, y_cut) = cut_run(t, span, u, ys[out], margin=1.0)
    n = t_cut.size if n_fft is None else n_fft
    f, H = transfer_function(t_cut, u_cut, y_cut, n, window)
    assert f[1] == pytest.approx(1 / (n * DT))
    b = in_band(f)
    hd = sampled_truth(f[b])[OUT[out]]
    hc = closed_form(f[b])[OUT[out]]
    w = np.ones(t_cut.size) if window is None else sweep_window(t_cut, span)
    leak = leakage_tol(t, u, ys[out], t_cut, w, n, hd, b)
    assert leak.max() < 2e-3  # the bound is tight enough to mean something
    tol = leak + sampling_tol(f[b], out) + 1e-12
    err = np.abs(H[b] / hc - 1)
    assert np.all(err <= tol)
    assert np.all(np.abs(np.abs(H[b]) / np.abs(hc) - 1) <= tol)  # gain
    assert np.all(np.abs(np.angle(H[b] / hc)) <= np.arcsin(np.minimum(tol, 1)))  # phase
    assert np.all(np.abs(H[b] / hd - 1) <= leak + 1e-12)  # the estimator alone


def test_zero_padding_only_samples_the_same_spectrum_more_densely(sweep):
    t, u, ys = sweep
    span = effective_span(t, u)
    t_cut, (u_cut, y_cut) = cut_run(t, span, u, ys["r"], margin=1.0)
    f1, H1 = transfer_function(t_cut, u_cut, y_cut, 4096, "sweep")
    f2, H2 = transfer_function(t_cut, u_cut, y_cut, 16384, "sweep")
    np.testing.assert_allclose(f2[::4], f1)
    b = f1 <= 5.0  # above, |U| is at rounding level
    np.testing.assert_allclose(H2[::4][b], H1[b], rtol=1e-9)


@pytest.mark.parametrize("out", ["r", "ay"])
def test_fft_ratio_with_sensor_noise_stays_within_the_noise_bound(sweep, out):
    t, u, ys = sweep
    rng = np.random.default_rng(11)
    su, sy = math.radians(0.2), 0.02 * np.std(ys[out])
    span = effective_span(t, u)
    t_cut, (u_cut, y_cut) = cut_run(t, span, u, ys[out], margin=1.0)
    w = sweep_window(t_cut, span)
    un = u_cut + rng.normal(0, su, t_cut.size)
    yn = y_cut + rng.normal(0, sy, t_cut.size)
    n = 4096
    f, H = transfer_function(t_cut, un, yn, n, w)
    b = in_band(f)
    hd, hc = sampled_truth(f[b])[OUT[out]], closed_form(f[b])[OUT[out]]
    uw = np.abs(np.fft.rfft(zero_pad(u_cut * w, n)))[b]
    noise = 4 * np.sqrt(sy**2 + np.abs(hd) ** 2 * su**2) * np.sqrt(np.sum(w**2)) / uw
    # first order in the noise: |dH| <= |N_y - H N_u| / |U_w| / (1 - |N_u| / |U_w|)
    noise = noise / (1 - 4 * su * np.sqrt(np.sum(w**2)) / uw) / np.abs(hd)
    tol = leakage_tol(t, u, ys[out], t_cut, w, n, hd, b) + sampling_tol(f[b], out) + noise
    assert np.all(np.abs(H[b] / hc - 1) <= tol)


def test_average_of_noisy_runs_and_its_intervals_cover_the_truth(sweep):
    """24 runs as in the seed (4.4.3), each with its own sensor noise and amplitude."""
    t, u, ys = sweep
    rng = np.random.default_rng(5)
    runs = []
    for _ in range(24):
        a = rng.uniform(0.9, 1.1)  # a linear system: the gain does not depend on it
        un = a * u + rng.normal(0, math.radians(0.3), t.size)
        yn = a * ys["r"] + rng.normal(0, 0.05 * np.std(ys["r"]), t.size)
        span = effective_span(t, un)
        t_cut, (uc, yc) = cut_run(t, span, un, yn, margin=1.0)
        runs.append((t_cut, uc, yc))
    f, Hs = transfer_functions(runs, window="sweep")
    b = in_band(f)
    hd = sampled_truth(f[b])[0]
    gain, glo, ghi, phase, plo, phi = (v[b] for v in gain_phase_intervals(Hs, 0.95))
    # eq. 4.8 is the radius of a disc around the mean: it covers the true gain at least as often
    # as a 95 % interval would; allow sampling scatter of the 50-odd bins
    assert np.mean((glo <= np.abs(hd)) & (np.abs(hd) <= ghi)) >= 0.9
    true_phase = np.degrees(np.angle(hd))
    assert np.mean((plo <= true_phase) & (true_phase <= phi)) >= 0.9
    np.testing.assert_allclose(average_transfer(Hs)[b], Hs[:, b].mean(axis=0))
    assert np.all(np.abs(gain / np.abs(hd) - 1) < 0.02)
    assert np.all(np.abs(phase - true_phase) < 1.0)


def test_transfer_functions_share_one_grid_and_reject_mixed_sample_rates(sweep):
    t, u, ys = sweep
    f, Hs = transfer_functions([(t, u, ys["r"]), (t[:2000], u[:2000], ys["r"][:2000])])
    assert Hs.shape == (2, t.size // 2 + 1) and f[1] == pytest.approx(1 / (t.size * DT))
    n, dt = common_length([t, t[:100]], duration=40.0)
    assert (n, dt) == (4000, pytest.approx(DT))
    t50 = np.arange(0, 10, 0.02)
    with pytest.raises(AnalysisError, match=r"different sample rates \(run 0: 100 Hz, run 1: 50 Hz"
                       ) as err:
        transfer_functions([(t, u, ys["r"]), (t50, np.sin(t50), np.sin(t50))])
    assert "sample time" in err.value.hint


# --------------------------------------------------------------------------- intervals

def test_gain_phase_intervals_follow_eq_4_8_and_4_9():
    rng = np.random.default_rng(2)
    Hs = (1.0 + 0.05 * rng.normal(size=(6, 4))) * np.exp(1j * rng.normal(0, 0.03, (6, 4)))
    Hs = Hs * np.exp(-1j * np.array([0.1, 0.5, 1.0, 2.5]))
    gain, glo, ghi, phase, plo, phi = gain_phase_intervals(Hs, 0.9)
    coef = stats.t.ppf(0.95, 5) / math.sqrt(6)
    hm = Hs.real.mean(0) + 1j * Hs.imag.mean(0)
    hg = coef * np.hypot(Hs.real.std(0, ddof=1), Hs.imag.std(0, ddof=1))
    np.testing.assert_allclose(gain, np.abs(hm))
    np.testing.assert_allclose(ghi - gain, hg)
    np.testing.assert_allclose(gain - glo, hg)
    np.testing.assert_allclose(phase, np.degrees(np.unwrap(np.angle(hm))))
    np.testing.assert_allclose(phi - phase, np.degrees(np.arcsin(hg / np.abs(hm))))
    np.testing.assert_allclose(phase - plo, phi - phase)


def test_large_phase_spread_uses_the_spread_of_the_phase_angles():
    """Runs scattered by +-70 deg around the mean: eq. 4.9 would give arcsin(> 0.5)."""
    ang = np.radians([-70.0, -30.0, 0.0, 30.0, 70.0, 10.0])
    Hs = np.exp(1j * ang)[:, None] * np.array([1.0, 1.0j])
    gain, glo, ghi, phase, plo, phi = gain_phase_intervals(Hs, 0.95)
    coef = stats.t.ppf(0.975, 5) / math.sqrt(6)
    dev = np.degrees(np.angle(np.exp(1j * (ang - np.angle(np.exp(1j * ang).mean())))))
    np.testing.assert_allclose(phi - phase, coef * np.sqrt(np.sum(dev**2) / 5))
    np.testing.assert_allclose(phase[1] - phase[0], 90.0)
    assert np.all(glo >= 0)
    # the mean inside the disc (runs all around the origin): phase spread capped at 180 deg
    ring = np.exp(1j * np.radians([0.0, 120.0, 240.0]))[:, None]
    _, glo, _, ph, lo, hi = gain_phase_intervals(ring * 1.0 + 0.01, 0.95)
    assert glo[0] == 0 and hi[0] - ph[0] == pytest.approx(180.0)


def test_gain_phase_intervals_need_two_runs():
    with pytest.raises(AnalysisError, match="at least 2 runs, got 1"):
        gain_phase_intervals(np.ones((1, 3), complex))


def test_unwrapped_phase_skips_nan_bins():
    H = np.exp(-1j * np.linspace(0, 6, 7)) * np.array([1, 1, np.nan, 1, 1, 1, 1])
    p = unwrapped_phase(H)
    assert np.isnan(p[2])
    np.testing.assert_allclose(np.delete(p, 2), -np.degrees(np.delete(np.linspace(0, 6, 7), 2)))


# --------------------------------------------------------------------------- H1 and coherence

def random_steer(duration=300.0, seed=1):
    """Filtered white noise (2nd-order Butterworth, 4 Hz) steering, about 3 deg rms."""
    rng = np.random.default_rng(seed)
    n = round(duration / DT)
    sos = signal.butter(2, 4.0, fs=1 / DT, output="sos")
    u = signal.sosfilt(sos, rng.normal(size=n + 500))[500:] * math.radians(5)
    t = np.arange(n) * DT
    return t, u, simulate(t, u)


@pytest.fixture(scope="module")
def steer():
    return random_steer()


def _derivatives(f, out, h=1e-3):
    hc = lambda x: closed_form(x)[OUT[out]]  # noqa: E731
    d1 = (hc(f + h) - hc(f - h)) / (2 * h)
    d2 = (hc(f + h) - 2 * hc(f) + hc(f - h)) / h**2
    return hc(f), d1, d2


@pytest.mark.parametrize("out", ["r", "ay"])
@pytest.mark.parametrize("noise", [0.0, 0.05])
def test_h1_of_random_steer_matches_the_closed_form(steer, out, noise):
    t, u, (r, ay) = steer
    y = {"r": r, "ay": ay}[out]
    y = y + np.random.default_rng(9).normal(0, noise * np.std(y), t.size)
    nperseg = 2048
    f, H, coh = h1_estimate(t, u, y, nperseg)
    b = (f >= 0.1) & (f <= 2.5)
    f, H, coh = f[b], H[b], coh[b]
    hd = sampled_truth(f)[OUT[out]]
    T = nperseg * DT
    n_d = (t.size - nperseg) // (nperseg // 2) + 1
    hc, d1, d2 = _derivatives(f, out)
    # input spectrum of the 4 Hz Butterworth: S ~ 1 / (1 + (f/4)^4)
    dlogS = 4 * f**3 / 4.0**4 / (1 + (f / 4.0) ** 4)
    bias = (np.abs(d2) / (6 * T**2) + np.abs(d1) * dlogS / (3 * T**2)) / np.abs(hc)
    eps = np.sqrt(1 - np.minimum(coh, 1)) / np.sqrt(coh) / math.sqrt(2 * n_d)
    tol = bias + 5 * eps
    assert np.all(np.abs(np.abs(H) / np.abs(hd) - 1) <= tol)
    assert np.all(np.abs(np.angle(H / hd)) <= tol)
    tol_c = tol + sampling_tol(f, out)
    assert np.all(np.abs(np.abs(H) / np.abs(hc) - 1) <= tol_c)


def test_coherence_of_the_noise_free_model_is_one_within_the_window_leakage(steer):
    t, u, (r, ay) = steer
    for out, y in (("r", r), ("ay", ay)):
        f, c = coherence(t, u, y, 2048)
        b = (f >= 0.1) & (f <= 2.5)
        hc, d1, _ = _derivatives(f[b], out)
        deficit = np.abs(d1) ** 2 / (3 * (2048 * DT) ** 2 * np.abs(hc) ** 2)
        assert np.all(1 - c[b] <= 5 * deficit + 1e-12)
        assert np.all(c[b] > 0.998)


def test_coherence_drops_as_noise_is_added(steer):
    t, u, (r, _) = steer
    rng = np.random.default_rng(4)
    f, c0 = coherence(t, u, r, 2048)
    b = (f >= 0.1) & (f <= 2.5)
    _, pyy = signal.welch(r, fs=1 / DT, nperseg=2048, detrend=False)
    means = []
    for level in (0.0, 0.3, 1.0, 3.0):
        sigma = level * np.std(r)
        _, c = coherence(t, u, r + rng.normal(0, sigma, t.size), 2048)
        means.append(c[b].mean())
        # output noise: g^2 = Syy / (Syy + Snn), white Snn = 2 sigma^2 dt (one-sided)
        pred = c0[b] * pyy[b] / (pyy[b] + 2 * sigma**2 * DT)
        # per bin the estimate scatters by sqrt(2) g (1 - g^2) / sqrt(n_d) (Bendat & Piersol),
        # up to 0.08 here (n_d = 28 segments), and is biased up by about (1 - g^2)^2 / n_d; the
        # band's 49 bins (about 25 independent ones, Hann) average it to 3 sigma + bias < 0.06
        assert abs(np.mean(c[b]) - np.mean(pred)) < 0.06
    assert all(a > b_ for a, b_ in zip(means, means[1:], strict=False))
    assert means[-1] < 0.9


def test_coherence_is_scipys_and_h1_shares_its_core(steer):
    t, u, (r, _) = steer
    f, c = coherence(t, u, r, 1024, window="hamming")
    f2, c2 = signal.coherence(u, r, fs=1 / DT, window="hamming", nperseg=1024, noverlap=512,
                              detrend=False)
    np.testing.assert_allclose(f, f2)
    np.testing.assert_allclose(c, c2, rtol=1e-10)
    _, h1, c3 = h1_estimate(t, u, r, 1024, window="hamming")
    np.testing.assert_allclose(c3, c, rtol=1e-12)
    _, pxy = signal.csd(u, r, fs=1 / DT, window="hamming", nperseg=1024, detrend=False)
    _, pxx = signal.welch(u, fs=1 / DT, window="hamming", nperseg=1024, detrend=False)
    np.testing.assert_allclose(h1, pxy / pxx, rtol=1e-10)
    # default: MATLAB's 8 segments at 50 % overlap
    f, _ = coherence(t, u, r)
    assert f[1] == pytest.approx(1 / (int(t.size // 4.5) * DT))


# --------------------------------------------------------------------------- usable band

def test_usable_band_of_a_sweep_covers_the_active_steering(sweep):
    t, u, ys = sweep
    span = effective_span(t, u)
    t_cut, (uc, rc) = cut_run(t, span, u, ys["r"], margin=1.0)
    f, c = coherence(t_cut, uc, rc)
    lo, hi = usable_band(f, c, 0.9, BAND)
    assert BAND[0] <= lo <= 0.3 and 1.9 <= hi <= BAND[1]
    # heavy output noise: the band shrinks from the top, where the sweep is fastest
    rng = np.random.default_rng(0)
    _, cn = coherence(t_cut, uc, rc + rng.normal(0, 0.5 * np.std(rc), rc.size))
    lo2, hi2 = usable_band(f, cn, 0.9, BAND)
    assert hi2 - lo2 < hi - lo


def test_usable_band_picks_the_coherent_band_around_the_declared_range():
    f = np.linspace(0, 5, 101)  # 0.05 Hz
    c = np.where((f >= 0.2) & (f <= 1.5), 0.99, 0.3)
    c[(f >= 2.0) & (f <= 2.2)] = 0.95
    assert usable_band(f, c) == (pytest.approx(0.2), pytest.approx(1.5))
    assert usable_band(f, c, f_range=(0.5, 3.0)) == (pytest.approx(0.5), pytest.approx(1.5))
    assert usable_band(f, c, f_range=(1.9, 3.0)) == (pytest.approx(2.0), pytest.approx(2.2))


def test_usable_band_errors_name_the_excited_band():
    f = np.linspace(0, 5, 101)
    c = np.where((f >= 0.2) & (f <= 2.0), 0.99, 0.3)
    with pytest.raises(AnalysisError, match=r"declared frequency range 3-4 Hz lies outside the "
                       r"excited band \(coherence >= 0.9: 0.2-2 Hz\)"):
        usable_band(f, c, 0.9, (3.0, 4.0))
    with pytest.raises(AnalysisError, match=r"coherence stays below 0.9 at every frequency; its "
                       r"maximum is 0.3") as err:
        usable_band(f, np.full(f.size, 0.3), 0.9)
    assert "threshold" in err.value.hint


def test_coherence_of_unrelated_signals_is_below_the_threshold_everywhere(steer):
    t, u, _ = steer
    y = np.random.default_rng(1).normal(size=t.size)
    f, c = coherence(t, u, y, 1024)
    with pytest.raises(AnalysisError, match="stays below 0.9 at every frequency"):
        usable_band(f, c, 0.9, BAND)


# --------------------------------------------------------------------------- properties

def _short_run(seed, n=600):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    u = np.convolve(rng.normal(size=n), np.ones(5) / 5, mode="same")
    y = signal.lfilter([0.2, 0.1], [1.0, -0.7], u)
    return t, u, y


@SETTINGS
@given(seed=st.integers(0, 2**16), a=st.floats(0.01, 100.0), sign=st.sampled_from([-1, 1]),
       b=st.floats(0.01, 100.0))
def test_gain_is_invariant_to_scaling_input_and_output_together(seed, a, sign, b):
    t, u, y = _short_run(seed)
    a = sign * a
    _, H = transfer_function(t, u, y, 1024)
    _, Ha = transfer_function(t, a * u, a * y, 1024)
    _, Hb = transfer_function(t, u, b * y, 1024)
    np.testing.assert_allclose(np.abs(Ha), np.abs(H), rtol=1e-9)
    np.testing.assert_allclose(np.abs(Hb), b * np.abs(H), rtol=1e-9)  # the output scales
    _, h1, c = h1_estimate(t, u, y, 128)
    _, h1a, ca = h1_estimate(t, a * u, a * y, 128)
    np.testing.assert_allclose(np.abs(h1a), np.abs(h1), rtol=1e-9)
    np.testing.assert_allclose(ca, c, rtol=1e-9)


@SETTINGS
@given(seed=st.integers(0, 2**16), shift=st.integers(1, 300))
def test_phase_is_unchanged_by_a_common_time_shift(seed, shift):
    t, u, y = _short_run(seed)
    n = 1024
    _, H = transfer_function(t, u, y, n)
    ts = np.arange(t.size + shift) * DT
    us, ys = (np.concatenate([np.zeros(shift), v]) for v in (u, y))
    _, Hs = transfer_function(ts, us, ys, n)
    np.testing.assert_allclose(Hs, H, rtol=1e-7, atol=1e-9 * np.abs(H).max())
    np.testing.assert_allclose(unwrapped_phase(Hs), unwrapped_phase(H), atol=1e-6)


@SETTINGS
@given(n_runs=st.integers(2, 8), seed=st.integers(0, 2**16))
def test_averaging_identical_runs_gives_the_run_and_zero_width_intervals(n_runs, seed):
    rng = np.random.default_rng(seed)
    H = (rng.normal(size=40) + 1j * rng.normal(size=40)) * 3.0
    Hs = np.tile(H, (n_runs, 1))
    np.testing.assert_allclose(average_transfer(Hs), H, rtol=1e-12)
    gain, glo, ghi, phase, plo, phi = gain_phase_intervals(Hs)
    np.testing.assert_allclose(gain, np.abs(H), rtol=1e-12)
    np.testing.assert_allclose(ghi - glo, 0, atol=1e-12 * np.abs(H).max())
    np.testing.assert_allclose(phi - plo, 0, atol=1e-9)
    np.testing.assert_allclose(phase, unwrapped_phase(H), atol=1e-9)


@SETTINGS
@given(n=st.integers(3, 2000), segments=st.integers(1, 60))
def test_composite_hann_matches_tukey_and_is_at_most_one(n, segments):
    w = composite_hann(n, segments)
    assert np.all(w >= 0) and np.all(w <= 1 + 1e-12)
    np.testing.assert_allclose(w, w[::-1], atol=1e-12)
    np.testing.assert_allclose(w, signal.windows.tukey(n, 2 / (segments + 1)), atol=1e-9)
