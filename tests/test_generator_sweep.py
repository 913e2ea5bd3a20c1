"""The bundled sine-sweep measurements (examples/generate_sine_sweep.py, data/sine_sweep_80kph/)
and the copied real track log (data/track_log/).

The tests of the committed files need only numpy and pandas.  The generator tests need the
optional dependency group ``generate`` (commonroad-vehicle-models) and are skipped without it.
The track-log copy is checked against the SHA-256 recorded in data/track_log/PROVENANCE.md, not
against the original (which lives outside the repository).
"""

from __future__ import annotations

import gzip
import hashlib
import importlib.util
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
SWEEP = ROOT / "data" / "sine_sweep_80kph"
TRACK = ROOT / "data" / "track_log"
COLUMNS = ["t", "SWA", "YawRate", "Ay", "vx"]
N_RUNS = 24
DURATION = 33.0  # s per file: lead-in 1.0-1.5 s + 30 s sweep (+ up to a half cycle) + lead-out
AMPLITUDE_DEG = 22.1  # protocol amplitude in the committed README (computed by the generator)
AY_TARGET = 4.0  # m/s^2 at steady state with AMPLITUDE_DEG
TRACK_COLUMNS = ["t", "delta", "yawRate", "ayCG", "vx", "beta_true"]
TRACK_SHA256 = "9821ab9a2fb82351ee32fb99b14a74ef84de71b16c4bb4584fcabbc8741707e7"  # uncompressed copy


def _generator():
    pytest.importorskip("vehiclemodels")
    name = "_vdspec_example_generate_sine_sweep"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / "generate_sine_sweep.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


def _runs() -> list[Path]:
    return sorted(SWEEP.glob("run*.csv"))


def _moving_average(x: np.ndarray, n: int) -> np.ndarray:
    return np.convolve(x, np.ones(n) / n, mode="same")


def _half_cycle_peaks(x: np.ndarray, min_peak: float) -> np.ndarray:
    """|x| at its extreme between consecutive sign changes; half cycles below min_peak dropped."""
    s = np.signbit(x)
    cuts = np.flatnonzero(s[1:] != s[:-1]) + 1
    peaks = np.array([np.abs(x[a:b]).max() for a, b in zip(cuts[:-1], cuts[1:], strict=True) if b > a])
    return peaks[peaks > min_peak]


def _low_frequency_amplitudes(df: pd.DataFrame) -> tuple[float, float]:
    """Median half-cycle amplitude of SWA (deg) and Ay (m/s^2) over t = 1 ... 9 s (0.2-0.36 Hz).

    Offsets removed with the lead-in median (t < 0.9 s, straight driving); noise reduced with a
    0.25 s moving average (at 0.36 Hz it lowers a peak by < 1.5 %)."""
    t = df["t"].to_numpy()
    lead = t < 0.9
    win = (t >= 1.0) & (t <= 9.0)
    out = []
    for col, min_peak in (("SWA", 5.0), ("Ay", 1.0)):
        x = df[col].to_numpy()
        x = _moving_average(x - np.median(x[lead]), 25)[win]
        out.append(float(np.median(_half_cycle_peaks(x, min_peak))))
    return out[0], out[1]


def _effective_span(df: pd.DataFrame) -> tuple[float, float]:
    """Seed 4.4.2/4.4.3 cut: last zero crossing of SWA before the first maximum, first zero crossing
    after the last maximum (maxima: extrema of the 5-sample moving average with |SWA| > 5 deg)."""
    t = df["t"].to_numpy()
    x = df["SWA"].to_numpy()
    x = x - np.median(x[t < 0.9])
    xs = _moving_average(x, 5)
    d = np.diff(xs)
    ext = np.flatnonzero(d[:-1] * d[1:] < 0) + 1
    big = ext[np.abs(xs[ext]) > 5.0]
    s = np.signbit(x)
    zc = np.flatnonzero(s[1:] != s[:-1])
    before = zc[zc < big[0]]
    after = zc[zc > big[-1]]
    assert len(before) and len(after), "no zero crossing before the first / after the last maximum"
    return float(t[before[-1]]), float(t[after[0]])


# --- the committed sweep files: pandas only, never skipped --------------------------------------


def test_sweep_files_parse_columns_sampling():
    paths = _runs()
    assert [p.name for p in paths] == [f"run{i:02d}.csv" for i in range(1, N_RUNS + 1)]
    n = int(round(DURATION / 0.01)) + 1
    for p in paths:
        assert p.read_text(encoding="utf-8").splitlines()[0] == ",".join(COLUMNS), p
        df = pd.read_csv(p)
        assert list(df.columns) == COLUMNS
        assert len(df) == n and not df.isna().any().any(), p
        t = df["t"].to_numpy()
        assert t[0] == 0.0 and t[-1] == pytest.approx(DURATION)
        np.testing.assert_allclose(np.diff(t), 0.01, atol=1e-9)
    readme = (SWEEP / "README.md").read_text(encoding="utf-8")
    assert "synthetic" in readme and "generate_sine_sweep.py" in readme
    assert f"**{AMPLITUDE_DEG:.1f} deg**" in readme


def test_sweep_lead_in_30_s_sweep_lead_out():
    """Straight before and after; about 30 s of active steering between the zero-crossing cuts."""
    lengths = []
    for p in _runs():
        df = pd.read_csv(p)
        t = df["t"].to_numpy()
        x = df["SWA"].to_numpy()
        x = _moving_average(x - np.median(x[t < 0.9]), 5)
        # lead-in: only sensor noise (std 0.1 deg) before 0.95 s; the driver starts at 1.0-1.5 s
        assert np.abs(x[5:95]).max() < 0.5, p
        active = np.flatnonzero(np.abs(x) > 1.0)
        t_on, t_off = t[active[0]], t[active[-1]]
        assert 1.0 <= t_on <= 1.8, p
        assert 29.9 <= t_off - t_on <= 30.8, p  # 30 s sound + up to a half cycle at 2 Hz
        assert DURATION - t_off >= 1.0, p  # lead-out
        start, end = _effective_span(df)
        assert 0.9 <= start and end <= DURATION - 0.5, p
        lengths.append(end - start)
    # the effective length varies from run to run (seed 4.4.3), always a little above 30 s
    assert 30.0 <= min(lengths) and max(lengths) <= 31.0 and np.ptp(lengths) > 0.1


def test_sweep_speed_80_kmh():
    means = []
    for p in _runs():
        vx = pd.read_csv(p)["vx"]
        assert 78.0 <= vx.mean() <= 82.0, p
        assert vx.between(77.5, 82.5).all(), p  # cruise control; sensor noise 0.1 km/h
        means.append(vx.mean())
    assert np.ptp(means) > 0.5  # the set speed varies run to run


def test_sweep_low_frequency_amplitude_near_4_m_s2():
    """Ay amplitude at 0.2-0.36 Hz near the 4 m/s^2 that defines the amplitude at steady state.

    Per run +-15 %: the driver's amplitude error and drift (up to +-10 %), the speed spread
    (+-1.5 % -> about +-3 % in gain), his lag (-1 %) and the vehicle's gain at 0.2-0.36 Hz, 1-3 %
    below steady state.  Mean of the 24 runs +-7.5 %: the random parts average out (about 1 %),
    the systematic -2 ... -5 % stays.  The gain Ay/SWA at low frequency must be close to the
    steady-state gain 4 m/s^2 / 22.1 deg whatever the driver did: mean within -6 % / +1 % (below
    steady state by the 1-3 % dynamic loss), each run within -10 % / +5 %.
    """
    ay, ratio = [], []
    for p in _runs():
        swa_lo, ay_lo = _low_frequency_amplitudes(pd.read_csv(p))
        assert 0.85 * AY_TARGET <= ay_lo <= 1.15 * AY_TARGET, (p, ay_lo)
        r = ay_lo / swa_lo / (AY_TARGET / AMPLITUDE_DEG)
        assert 0.90 <= r <= 1.05, (p, r)
        ay.append(ay_lo)
        ratio.append(r)
    assert 0.925 * AY_TARGET <= np.mean(ay) <= 1.075 * AY_TARGET, np.mean(ay)
    assert 0.94 <= np.mean(ratio) <= 1.01, np.mean(ratio)
    assert np.ptp(ay) > 0.1  # the amplitude varies run to run


def test_sweep_frequency_content_reaches_2_hz():
    """Zero-crossing rate rises from about 0.2 Hz to about 2 Hz (+-4 % driver frequency error)."""
    df = pd.read_csv(SWEEP / "run01.csv")
    t = df["t"].to_numpy()
    x = df["SWA"].to_numpy()
    x = _moving_average(x - np.median(x[t < 0.9]), 5)
    up = np.flatnonzero((x[:-1] < 0.0) & (x[1:] >= 0.0) & (np.abs(t[:-1] - 16.0) < 15.0))
    periods = np.diff(t[up])
    periods = periods[periods > 0.3]  # noise near the ends
    assert 1.0 / periods[0] == pytest.approx(0.21, rel=0.15)
    assert 1.0 / periods[-1] == pytest.approx(1.95, rel=0.1)


# --- the generator (optional dependency 'generate') ---------------------------------------------


@pytest.fixture(scope="module")
def amplitude():
    return _generator().nominal_amplitude()


def test_generator_amplitude_from_steady_state(amplitude):
    assert amplitude["amplitude_deg"] == pytest.approx(AMPLITUDE_DEG, abs=1e-9)
    assert amplitude["response"]["lateral_acceleration"] == pytest.approx(AY_TARGET, rel=1e-4)
    assert amplitude["response"]["lateral_acceleration_spread"] < 0.01  # it is a steady state
    assert abs(amplitude["exact_deg"] - AMPLITUDE_DEG) <= 0.05


def test_generator_reproduces_committed_run01(tmp_path, amplitude):
    gen = _generator()
    rows = gen.generate(tmp_path, seed=gen.SEED, duration=DURATION, amplitude_deg=amplitude["amplitude_deg"],
                        runs=[1], write_readme=False)
    assert [r["run"] for r in rows] == ["run01"]
    assert (tmp_path / "run01.csv").read_bytes() == (SWEEP / "run01.csv").read_bytes()


def test_generator_short_sweep_deterministic(tmp_path):
    """A shortened sweep (function parameters): byte-identical twice, lead-in and lead-out kept."""
    gen = _generator()
    kw = dict(seed=gen.SEED, duration=6.0, sweep_time=3.0, amplitude_deg=AMPLITUDE_DEG, runs=[3], write_readme=False)
    a = gen.generate(tmp_path / "a", **kw)
    gen.generate(tmp_path / "b", **kw)
    assert (tmp_path / "a" / "run03.csv").read_bytes() == (tmp_path / "b" / "run03.csv").read_bytes()
    r = a[0]
    assert 1.0 <= r["t_start"] <= 1.5 and 3.0 <= r["t_end"] - r["t_start"] <= 3.3
    df = pd.read_csv(tmp_path / "a" / "run03.csv")
    assert len(df) == 601 and list(df.columns) == COLUMNS
    with pytest.raises(ValueError, match="too short"):
        gen.generate(tmp_path / "c", **{**kw, "duration": 4.0})


# --- the track log copy: no access to the original needed ---------------------------------------


def test_track_log_copy_matches_recorded_sha256():
    raw = gzip.decompress((TRACK / "track_log.csv.gz").read_bytes())
    assert hashlib.sha256(raw).hexdigest() == TRACK_SHA256
    prov = (TRACK / "PROVENANCE.md").read_text(encoding="utf-8")
    assert TRACK_SHA256 in prov  # the recorded hash of the original's chosen columns
    lines = raw.decode("ascii").split("\n")
    assert lines[0] == ",".join(TRACK_COLUMNS) and lines[-1] == ""
    assert len(lines) - 2 == 55001


def test_track_log_parses_and_has_license():
    df = pd.read_csv(TRACK / "track_log.csv.gz")
    assert list(df.columns) == TRACK_COLUMNS and len(df) == 55001 and not df.isna().any().any()
    t = df["t"].to_numpy()
    assert t[0] == pytest.approx(149.99) and t[-1] == pytest.approx(699.99)
    np.testing.assert_allclose(np.diff(t), 0.01, atol=1e-6)
    assert 16.0 < df["vx"].min() and df["vx"].max() < 62.0  # m/s
    lic = (TRACK / "LICENSE").read_text(encoding="utf-8")
    assert lic.startswith("MIT License") and "Blanco-Claraco" in lic
