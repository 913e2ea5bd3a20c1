"""The spectra of one run derived from one windowed FFT per signal (issue 9): `InputSpectra`
computes the input's FFT and Welch segment FFTs once and every output's auto and cross spectra
from them. Against scipy.signal.csd / welch / coherence on random and analytic signals, and the
pipelines (sine sweep by FFT ratio and by H1, random steer) against the same pipelines with the
spectra computed as before (three csd calls per output, the input's spectrum every time):
differences at most 1e-9 relative (on scipy 1.17 they are byte-identical: the arithmetic is
csd's)."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
from scipy import signal

sys.path.insert(0, str(Path(__file__).parent))
import synthetic_random  # noqa: E402
import synthetic_sweep  # noqa: E402

from vdspec.errors import AnalysisError  # noqa: E402
from vdspec.maneuvers.random_steer import pipeline as rsp  # noqa: E402
from vdspec.maneuvers.sine_sweep import pipeline as swp  # noqa: E402
from vdspec.results import validate  # noqa: E402
from vdspec.signals import spectral  # noqa: E402
from vdspec.signals.spectral import InputSpectra, coherence, h1_estimate, transfer_function  # noqa: E402
from vdspec.spec import load_spec  # noqa: E402

RTOL = 1e-9
DT = 0.01


def _signals(kind: str, n: int, seed: int = 0):
    """(t, u, [y1, y2]): white noise through FIR filters plus noise ("random"), or sums of
    sines and a chirp through a known gain and delay ("analytic")."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    if kind == "random":
        u = rng.normal(size=n)
        ys = [np.convolve(u, [0.5, 0.3, 0.2], "same") + 0.1 * rng.normal(size=n),
              np.convolve(u, [0.1, -0.4, 0.8, 0.2], "same") + 0.3 * rng.normal(size=n)]
    else:
        u = np.sin(2 * np.pi * 0.7 * t) + 0.5 * np.sin(2 * np.pi * 3.1 * t + 0.4) + signal.chirp(t, 0.2, t[-1], 5.0)
        ys = [2.0 * np.sin(2 * np.pi * 0.7 * (t - 0.05)) + np.sin(2 * np.pi * 3.1 * (t - 0.05) + 0.4),
              -0.3 * u + 0.01 * np.cos(2 * np.pi * 1.3 * t)]
    return t, u, ys


CASES = [  # (n, nperseg, overlap, window)
    (3301, None, 0.5, "hann"),
    (3000, 655, 0.5, "hann"),
    (12000, 2048, 0.5, "hann"),
    (1000, 101, 0.3, "hamming"),
    (777, 777, 0.5, "hann"),   # one segment
    (500, 64, 0.0, "hann"),    # no overlap, even nperseg
    (1500, 333, 0.75, "blackman"),
]


@pytest.mark.parametrize("kind", ["random", "analytic"])
@pytest.mark.parametrize(("n", "nperseg", "overlap", "window"), CASES)
def test_welch_spectra_are_scipys_csd(kind, n, nperseg, overlap, window):
    t, u, ys = _signals(kind, n)
    spectra = InputSpectra(t, u, nperseg=nperseg, overlap=overlap, segment_window=window)
    seg = int(n // 4.5) if nperseg is None else nperseg
    kw = dict(fs=1 / DT, window=window, nperseg=seg, noverlap=int(overlap * seg), detrend=False)
    f_ref, pxx_ref = signal.welch(u, **kw)
    for y in ys:  # one input spectrum for every output
        f, pxx, pyy, pxy = spectra.spectra(y)
        np.testing.assert_allclose(f, f_ref, rtol=RTOL)
        np.testing.assert_allclose(pxx, pxx_ref, rtol=RTOL)
        np.testing.assert_allclose(pyy, signal.welch(y, **kw)[1], rtol=RTOL)
        np.testing.assert_allclose(pxy, signal.csd(u, y, **kw)[1], rtol=RTOL)
        _, c_ref = signal.coherence(u, y, **kw)
        np.testing.assert_allclose(spectra.coherence(y)[1], c_ref, rtol=RTOL)
        _, h1, c = spectra.h1(y)
        np.testing.assert_allclose(h1, signal.csd(u, y, **kw)[1] / pxx_ref, rtol=RTOL)
        np.testing.assert_allclose(c, c_ref, rtol=RTOL)


def test_several_outputs_of_one_input_equal_the_one_run_functions():
    t, u, ys = _signals("random", 3301, seed=3)
    w = spectral.composite_hann(t.size, 40)
    spectra = InputSpectra(t, u, n_fft=4000, window=w, nperseg=733)
    welch = InputSpectra(t, u, nperseg=1024, overlap=0.5)
    for y in ys:
        for a, b in zip(spectra.transfer(y), transfer_function(t, u, y, 4000, w), strict=True):
            np.testing.assert_array_equal(a, b)
        for a, b in zip(spectra.coherence(y), coherence(t, u, y, 733), strict=True):
            np.testing.assert_array_equal(a, b)
        for a, b in zip(welch.h1(y), h1_estimate(t, u, y, 1024), strict=True):
            np.testing.assert_array_equal(a, b)


def test_fft_ratio_is_y_over_u_and_nan_where_u_is_zero():
    t = np.arange(64) * DT
    u = np.zeros(64)
    u[10] = 1.0  # a unit impulse: U = exp(-2 pi i k 10 / n), never 0
    y = 2.0 * np.roll(u, 3)
    f, H = transfer_function(t, u, y)
    np.testing.assert_allclose(H, 2.0 * np.exp(-2j * np.pi * np.arange(33) * 3 / 64), rtol=1e-12)
    u = np.cos(2 * np.pi * 8 * t / (64 * DT))  # only bin 8
    _, H = transfer_function(t, u, u)
    assert np.isnan(H[0]) or H[0] == pytest.approx(1.0)
    assert H[8] == pytest.approx(1.0)


def test_errors_come_in_the_order_of_the_one_run_functions():
    t, u, (y, _) = _signals("random", 200)
    bad = y.copy()
    bad[5] = np.nan
    with pytest.raises(AnalysisError, match=r"error: y contains 1 NaN"):
        InputSpectra(t, u, nperseg=4).coherence(bad)  # the output's fault first
    with pytest.raises(AnalysisError, match="nperseg must be between 8"):
        InputSpectra(t, u, nperseg=4).coherence(y)
    with pytest.raises(AnalysisError, match="cannot zero-pad 200 samples"):
        InputSpectra(t, u, n_fft=100).transfer(y)
    with pytest.raises(AnalysisError, match=r"error: u contains"):
        InputSpectra(t, bad)


# --------------------------------------------------------------------------- whole pipelines


class CsdSpectra(InputSpectra):
    """The spectra as computed before issue 9: per output the input's FFT again and three
    scipy.signal.csd calls (Pxx, Pyy, Pxy)."""

    outputs = 0  # how many outputs went through it (the patch took effect)

    def transfer(self, y):
        CsdSpectra.outputs += 1
        t, u = self.t, self.u
        _, y = spectral.check_record(t, y, name="y")
        w = spectral._window_values(self._window, t, u)
        U = np.fft.rfft(spectral.zero_pad(u * w, self.n))
        Y = np.fft.rfft(spectral.zero_pad(y * w, self.n))
        with np.errstate(divide="ignore", invalid="ignore"):
            H = np.where(U != 0, Y / np.where(U != 0, U, 1.0), np.nan)
        return np.fft.rfftfreq(self.n, float((t[-1] - t[0]) / (t.size - 1))), H

    def spectra(self, y):
        CsdSpectra.outputs += 1
        t, u = self.t, self.u
        _, y = spectral.check_record(t, y, name="y")
        nperseg, overlap, window = self._settings
        nperseg = int(t.size // 4.5) if nperseg is None else int(nperseg)
        kw = dict(fs=(t.size - 1) / (t[-1] - t[0]), window=window, nperseg=nperseg,
                  noverlap=int(overlap * nperseg), detrend=False)
        f, pxx = signal.csd(u, u, **kw)
        _, pyy = signal.csd(y, y, **kw)
        _, pxy = signal.csd(u, y, **kw)
        return f, pxx.real, pyy.real, pxy


def _close(a, b, path="") -> list[str]:
    """Where documents a and b differ: numbers by more than RTOL relative, anything else at all."""
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            return [f"{path}: keys {sorted(set(a) ^ set(b))}"]
        return [d for k in a for d in _close(a[k], b[k], f"{path}.{k}")]
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        if len(a) != len(b):
            return [f"{path}: length {len(a)} != {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b, strict=True)) for d in _close(x, y, f"{path}[{i}]")]
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        x, y = np.asarray(a), np.asarray(b)
        if x.shape != y.shape:
            return [f"{path}: shape {x.shape} != {y.shape}"]
        if x.dtype.kind in "fc" or y.dtype.kind in "fc":
            ok = np.isclose(x, y, rtol=RTOL, atol=0.0, equal_nan=True)
            return [] if ok.all() else [f"{path}: {np.count_nonzero(~ok)} values differ"]
        return [] if np.array_equal(x, y) else [f"{path}: arrays differ"]
    if isinstance(a, float) and isinstance(b, float):
        same = (math.isnan(a) and math.isnan(b)) or abs(a - b) <= RTOL * max(abs(a), abs(b))
        return [] if same else [f"{path}: {a!r} != {b!r}"]
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]


def _maneuvers(spec_path: Path) -> list[dict]:
    doc = validate(load_spec(spec_path))
    for m in doc["maneuvers"]:
        assert m["error"] is None, m["error"]
    return doc["maneuvers"]


@pytest.mark.parametrize("analysis", ["", "analysis: {estimator: h1, h1: {segment: 8 s}}\n"],
                         ids=["fft", "h1"])
def test_sine_sweep_results_equal_those_of_the_csd_spectra(tmp_path, analysis):
    spec = synthetic_sweep.make_project(tmp_path / "p", n_runs=3, analysis=analysis)
    new = _maneuvers(spec)
    CsdSpectra.outputs = 0
    with mock.patch.object(swp, "InputSpectra", CsdSpectra):
        old = _maneuvers(spec)
    assert CsdSpectra.outputs >= 3 * 2 * 2  # runs x (measured, simulated) x signals
    assert _close(new, old) == []
    assert any(c["band"] for m in new for c in m["checks"])  # the curves were judged


def test_random_steer_results_equal_those_of_the_csd_spectra(tmp_path):
    spec = synthetic_random.make_project(tmp_path / "p")
    new = _maneuvers(spec)
    CsdSpectra.outputs = 0
    with mock.patch.object(rsp, "InputSpectra", CsdSpectra):
        old = _maneuvers(spec)
    assert CsdSpectra.outputs >= 4 * 2  # runs x (measured, simulated)
    assert _close(new, old) == []
    assert any(c["band"] for m in new for c in m["checks"])
