"""Sample-rate and time-shift invariance (issue 12, item 9) of the ISO 7401 step steer (seed 4.3),
sine sweep and random steer (seed 4.4); and, for the step steer, item 6 (a broken run is left
out of what it breaks, named).

"The same physical run" is built as in tests/test_sample_rate_invariance.py (its module doc):
every signal is a function of continuous time evaluated at the sample times, and the run is
sampled at 50, 100, 200, 500 and 1000 Hz, moved by a physical delay (the maneuver starts later in
the record: the sampling grid, the sliding steady-state test intervals and the cut of a sweep
meet it at another phase) and by an offset of the time stamps. Steering is analytic (a ramp, a
log sweep ending on a zero of its phase, a sum of sines); the vehicle's response is the exact
ramp response of a second-order system (step), its simulation at 1 kHz decimated (sweep: 1000 Hz
is a multiple of every rate) or the exact steady-state response to each sine (random steer);
the model's simulated outputs are another such vehicle, built the same way (the simulator is
replaced by them, so the test sees the analysis only). Noise is a sum of 48 sines below 20 Hz
(`band_noise`), the same signal at every rate and resolved by the 50 Hz grid. The pipelines run
whole (`analyse`, with the loader and the simulator replaced by these runs).

Run acceptance: the same runs are analysed (none left out, or the same ones), the steady-state
test settles the same windows, the same runs are members of each signal's frequency response.

Tolerances (why they are what they are):

* step steer, times (reference time, response, rise, delay, settling times) within one sample
  period of the coarser grid: they are crossings interpolated linearly between two samples; the
  interpolation error of the smooth response is ``dt^2 |z''| / (8 |z'|)``, well below dt, and
  the noise's interpolation error divided by the response's slope adds a few ms at 50 Hz;
* step steer, values: the initial and final values are means over spans of about 1-3 s that
  start and end on a sample of each grid (a delay moves the steering's initial steady interval,
  a union of 1 s test intervals started every 0.1 s from the record's start, by up to a few
  tenths of a second; it ends before the output moves): the means move by a share of the noise,
  so the levels agree within half the noise std and the gains within that over the step;
  peak value and overshoot ratio: the coarse grid's maximum misses the continuous one by up to
  ``max|y''| dt^2 / 8`` (a parabola through three samples), ``y''`` dominated by the 20 Hz noise
  (``(2 pi 20 Hz)^2`` times its amplitude), plus half the noise std for the levels;
* step steer, peak time: on a response with noise the maximum of the first lobe is flat over a
  few tens of ms, and the noise has several local maxima there whose heights differ by less than
  the coarse grid's sampling error of a maximum (above): the coarse grid may pick another of
  them (measured: 60 ms apart at 100 Hz). So the peak time must be a time at which the 1 kHz
  record is within that sampling error of its first-lobe maximum, within one coarse sample;
* sine sweep, random steer: the frequency grid is ``1 / (n_fft dt)`` (the cut's length in
  seconds, which varies by one or two samples between grids) and the coherence grid
  ``1 / (nperseg dt)`` (sweep: a share of the shortest cut; random steer: ``analysis.segment``
  in seconds): so gain and phase are compared at the same frequencies, interpolated linearly
  between bins; the judged band's ends lie on the coherence grid, within one coherence bin of
  each grid. The transforms of the same band-limited signals sampled at two rates agree (no
  aliasing below 25 Hz, a window that tapers to 0) but for the aliasing of the slope steps where
  the sweep starts and ends, and the window's flanks quantised to samples: each run's complex H
  is taken to agree within EPS_H = 0.5 % (gain relative, phase EPS_H rad = 0.29 deg; measured:
  averaged sweep gain 0.12 % at 50 Hz, 0.08 % at 100 Hz, phase 0.1 deg; random steer 1e-9,
  its segments are durations). The Student-t bounds take the difference of the runs: they move by
  up to ``1 + sqrt(2) coef`` times that, ``coef = t(0.975, n - 1) / sqrt(n)`` (13.7 with two
  runs; measured 3.3 % of the gain, 1.8 deg). Characteristic values within EPS_H alike; a peak
  frequency within the band where the vehicle's gain is within 2 EPS_H of its maximum (a flat
  resonance, damping ratio 0.55: 0.16 Hz either side) plus one bin of each grid (measured 1.6
  bins): a peak-frequency check near its bound may change its verdict, so verdicts are not
  compared, run acceptance is;
* random steer, delay: the Welch segments start at the record's first sample, so a run whose
  maneuver starts later is another set of segments of the same stationary signal, its H1
  another draw of the estimator's random error: the rates are compared at the same delay (the
  time-stamp offset still varies);
* random steer, time lag: the cross-correlation peak is parabola-refined; within one coarse
  sample (measured 0.002 samples).

Measured (this file's examples, worst case over rates, in coarser-grid samples): step steer
crossings <= 0.7 dt, reference time <= 0.04 dt, peak times of the noisy measurements up to 6 dt
(60 ms at 100 Hz, the flat noisy maximum above), peak values and gains <= 0.4 %.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import replace
from pathlib import Path
from unittest import mock

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import signal, stats

sys.path.insert(0, str(Path(__file__).parent))
import synthetic  # noqa: E402
import synthetic_random  # noqa: E402
import synthetic_sweep  # noqa: E402
from test_sample_rate_invariance import (  # noqa: E402
    DELAYS,
    FINE,
    OFFSETS,
    RATES,
    SETTINGS,
    band_noise,
    grid,
    near,
)
from test_step_settledness import Response  # noqa: E402

from vdspec.data import Run, load_runs  # noqa: E402
from vdspec.maneuvers import span_mean  # noqa: E402
from vdspec.maneuvers.random_steer import pipeline as rsp  # noqa: E402
from vdspec.maneuvers.sine_sweep import pipeline as swp  # noqa: E402
from vdspec.maneuvers.step_steer import pipeline as ssp  # noqa: E402
from vdspec.maneuvers.step_steer.settle import settledness  # noqa: E402
from vdspec.report import write_html  # noqa: E402
from vdspec.report.html import validate_results  # noqa: E402
from vdspec.results import results_json, validate  # noqa: E402
from vdspec.signals.spectral import grid_step  # noqa: E402
from vdspec.signals.steady_state import INDEPENDENT_INTERVAL  # noqa: E402
from vdspec.spec import load_spec  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


class Simulations:
    """Stands in for the `Simulator`: the simulated outputs of each run, made with the run."""

    def __init__(self, sims: dict[int, dict]):
        self.sims = sims

    def submit_run(self, run):
        return None

    def simulate_runs(self, runs):
        return [self.sims[id(r)] for r in runs]


def analysed(module, spec, maneuver, runs: list[Run], sims: list[dict], fs: int) -> dict:
    """``module.analyse`` of ``runs`` (their simulations ``sims``) at the sample time 1/fs."""
    m = replace(maneuver, analysis={**maneuver.analysis, "sample_time": 1.0 / fs})
    with mock.patch.object(module, "load_analysed_runs", lambda *_a, **_k: runs):
        return module.analyse(spec, m, Simulations({id(r): s for r, s in zip(runs, sims, strict=True)}))


@pytest.fixture(scope="module")
def projects(tmp_path_factory) -> dict:
    """The synthetic projects' specs (their maneuvers and criteria; their run files are not used)."""
    root = tmp_path_factory.mktemp("h9")
    step = synthetic.make_project(root / "step", n_runs=2, criteria=STEP_CRITERIA)
    sweep = synthetic_sweep.make_project(root / "sweep", n_runs=2, criteria=SWEEP_CRITERIA)
    rand = synthetic_random.make_project(root / "random")
    return {name: load_spec(path) for name, path in (("step", step), ("sweep", sweep), ("random", rand))}


# --------------------------------------------------------------------------------------------
# ISO 7401 step steer (seed 4.3)

STEP_METRICS = {"steady_state_gain": {}, "response_time": {"level": 0.9}, "rise_time": {"low": 0.1, "high": 0.9},
                "delay_time": {"level": 0.5}, "peak_time": {"hysteresis": 0.01}, "peak_value": {"hysteresis": 0.01},
                "overshoot_ratio": {"hysteresis": 0.01}, "settling_time": {"band": 0.05}}
STEP_TIMES = ("response_time", "rise_time", "delay_time", "settling_time")
STEP_CRITERIA = "".join(
    f"- id: C-{i}\n  verifies: [REQ-{1 if name == 'steady_state_gain' else 2}]\n  metric: {name}\n"
    f"  signals: [yaw_rate, lateral_acceleration]\n  allowance: 5 %\n"
    for i, name in enumerate(STEP_METRICS)) + ("- id: C-EDZ\n  verifies: [REQ-2]\n  metric: edz\n"
                                             "  signals: [yaw_rate]\n  allowance: 5 %\n")
STEP_NOISE = {"steering_wheel_angle": math.radians(0.1), "yaw_rate": math.radians(0.1),
              "lateral_acceleration": 0.03}  # tests/synthetic.py's sensors
STEP_OUTPUTS = ("yaw_rate", "lateral_acceleration")
NOISE_FMAX = 20.0  # Hz: band_noise's highest frequency


class StepRun:
    """A driver's step (tests/synthetic.py's draws: 40 +- 3 deg in 0.10-0.15 s at 2-2.5 s, 70 +-
    2 km/h, 8 s), the yaw rate the exact ramp response of K wn^2 / (s^2 + 2 zeta wn s + wn^2),
    ay = vx r, band-limited noise; the simulated outputs those of ``model`` (noise-free)."""

    def __init__(self, seed: int, system: dict | None = None, model: dict | None = None,
                 noise: dict | None = None):
        rng = np.random.default_rng([7401, 9, seed])
        self.system = {**synthetic.TRUE, **(system or {})}
        self.model = {**synthetic.TRUE, "K": 0.31, "zeta": 0.6, **(model or {})}
        self.t_step = 2.0 + rng.uniform(0.0, 0.5)
        self.final = math.radians(40.0 + rng.uniform(-3, 3))
        self.ramp = 0.1 + rng.uniform(0.0, 0.05)
        self.vx = (70.0 + rng.uniform(-2, 2)) / 3.6
        self.sigma = {**STEP_NOISE, **(noise or {})}
        self.noise = {k: band_noise(rng, s, NOISE_FMAX) for k, s in self.sigma.items()}

    def yaw(self, tp: np.ndarray, p: dict) -> np.ndarray:
        mid = tp - self.t_step - 0.5 * self.ramp  # from the ramp's midpoint
        return p["K"] * self.final * Response(p["wn"], p["zeta"]).ramp(mid, self.ramp)

    def sample(self, fs: int, delay: float = 0.0, offset: float = 0.0, duration: float = 8.0) -> tuple[Run, dict]:
        t = grid(fs, duration + delay)
        tp = t - delay
        u = self.final * np.clip((tp - self.t_step) / self.ramp, 0.0, 1.0)
        r, rm = self.yaw(tp, self.system), self.yaw(tp, self.model)
        clean = {"steering_wheel_angle": u, "yaw_rate": r, "lateral_acceleration": self.vx * r}
        sig = {k: y + self.noise[k](tp) for k, y in clean.items()}
        sig["speed"] = np.full(t.size, self.vx)
        return (Run(name="run", path=Path("run.csv"), t=t + offset, signals=sig),
                {"yaw_rate": rm, "lateral_acceleration": self.vx * rm})


def step_doc(spec, runs: list[StepRun], fs: int, delay: float = 0.0, offset: float = 0.0) -> dict:
    sampled = [r.sample(fs, delay, offset) for r in runs]
    for k, (run, _) in enumerate(sampled):
        sampled[k] = (replace(run, name=f"run{k + 1:02d}"), sampled[k][1])
    return analysed(ssp, spec, spec.maneuvers[0], [r for r, _ in sampled], [s for _, s in sampled], fs)


def _step_values(doc: dict) -> dict:
    """(run index or "average", source, signal, metric) -> value, from the results part."""
    out = {}
    for i, r in enumerate(doc["runs"]):
        for src, per in r["metrics"].items():
            for s, vals in per.items():
                for k, v in vals.items():
                    out[(i, src, s, k)] = v
    for src, per in doc["average"].items():
        for s, vals in per.items():
            for k, v in vals.items():
                out[("average", src, s, k)] = v
    return out


def _metric_name(key: str) -> str:
    return key.split("@")[0]


def _peak_tolerance(run: StepRun, source: str, signal: str, dt: float) -> float:
    """The coarse grid's sampling error of a maximum (module doc), in the signal's unit: a
    parabola through three samples of y misses its maximum by up to max|y''| dt^2 / 8; y'' is the
    noise's (each of its 48 sines at most (2 pi 20 Hz)^2 sigma sqrt(2/48), and they do not all
    peak together: 3 times the std of y'', ``sigma (2 pi)^2 sqrt(mean f^4)``, f uniform in
    (0, 20 Hz)) plus the response's (wn^2 times the step)."""
    sigma = run.sigma[signal] if source == "experiment" else 0.0
    noise_curv = 3.0 * sigma * (2.0 * math.pi) ** 2 * math.sqrt(NOISE_FMAX ** 4 / 5.0)
    step = abs(run.system["K"] * run.final) * (run.vx if signal == "lateral_acceleration" else 1.0)
    return (noise_curv + run.system["wn"] ** 2 * step) * dt ** 2 / 8.0


def _near_maximum_times(run: StepRun, delay: float, signal: str, source: str, tol: float,
                        t_ref: float) -> np.ndarray:
    """Times (relative to the reference time ``t_ref`` of the 1 kHz record) at which the 1 kHz
    record of the first lobe is within ``tol`` of its maximum."""
    rec, sim = run.sample(FINE, delay)
    y = rec.signals[signal] if source == "experiment" else sim[signal]
    t = rec.t - t_ref
    lobe = (t > 0.1) & (t < 1.0)  # the first lobe of these vehicles (peak near 0.4 s)
    return t[lobe][y[lobe] * np.sign(run.final) >= np.max(y[lobe] * np.sign(run.final)) - tol]


def assert_step_agrees(got: dict, ref: dict, runs: list[StepRun], dt: float, shift: float, delay: float,
                       where: str) -> None:
    assert [r.get("left_out") for r in got["runs"]] == [None] * len(runs), where  # every run analysed
    for i, (g, r) in enumerate(zip(got["runs"], ref["runs"], strict=True)):
        assert near(g["reference_time"] - shift, r["reference_time"], dt), (where, i, g["reference_time"])
        for side in ("initial", "final"):  # means over seconds: half the steering's noise
            assert near(g["levels"][side], r["levels"][side], 0.5 * STEP_NOISE["steering_wheel_angle"]), (where, i)
    # the same windows settled: no check is ERROR (unsettled, or otherwise), on every grid
    assert [c["verdict"] for c in got["checks"] if c["verdict"] == "ERROR"] == [], where
    gv, rv = _step_values(got), _step_values(ref)
    assert gv.keys() == rv.keys()
    for key, want in rv.items():
        run_i, src, s, metric = key[0], key[1], key[2], _metric_name(key[3])
        have = gv[key]
        if want is None or have is None:
            assert have is None and want is None, (where, key, have, want)
            continue
        run = runs[0] if run_i == "average" else runs[run_i]
        sigma = STEP_NOISE[s] if src == "experiment" else 0.0
        step = abs(run.system["K"] * run.final) * (run.vx if s == "lateral_acceleration" else 1.0)
        if metric in STEP_TIMES:
            assert near(have, want, dt), (where, key, have, want)
        elif metric == "steady_state_gain":  # levels within half the noise, over the step
            assert near(have / want, 1.0, sigma / step + STEP_NOISE["steering_wheel_angle"] / abs(run.final)
                        + 1e-9), (where, key, have, want)
        elif metric == "peak_value":  # the maximum's sampling error, the levels' share of the noise
            assert near(have, want, _peak_tolerance(run, src, s, dt) + sigma), (where, key, have, want)
        elif metric == "overshoot_ratio":  # (y_peak - y0) / (yss - y0): both parts
            tol = (_peak_tolerance(run, src, s, dt) + sigma + abs(want) * sigma) / step
            assert near(have, want, tol), (where, key, have, want)
        elif metric == "peak_time":
            tol = _peak_tolerance(run, src, s, dt)
            if run_i == "average":  # the averaged signals' 1 kHz record: the reference's series
                t = np.asarray(ref["series"]["t"], float)
                y = np.asarray(ref["series"][s]["experiment_mean" if src == "experiment" else "simulation_mean"])
                lobe = (t > 0.1) & (t < 1.0)
                candidates = t[lobe][y[lobe] >= np.max(y[lobe]) - tol]
            else:
                candidates = _near_maximum_times(run, 0.0, s, src, tol, ref["runs"][run_i]["reference_time"])
            assert np.min(np.abs(candidates - have)) <= dt, (where, key, have, want)


@SETTINGS
@given(seed=st.integers(0, 2**16), delay=DELAYS, offset=OFFSETS)
def test_step_steer_runs_and_metrics_are_the_same_at_every_rate_and_shift(projects, seed, delay, offset):
    """Two runs of a step steer: the reference time, the levels, the settled windows and every
    metric (per run and of the averaged signals, measured and simulated) agree on every grid,
    delayed and with shifted time stamps."""
    spec = projects["step"]
    runs = [StepRun(seed), StepRun(seed + 1)]
    ref = step_doc(spec, runs, FINE)
    for fs in RATES:
        got = step_doc(spec, runs, fs, delay, offset)
        assert_step_agrees(got, ref, runs, 1.0 / fs, delay + offset, delay, f"{fs} Hz")


def test_step_settledness_of_a_noisy_drifting_output_is_the_same_at_every_rate():
    """The final-value window's test (settle.py) of an output drifting by 6 % of the step per s
    (the halves of every 1 s test interval differ by 3 %, more than the 2 % settle_tolerance)
    under noise of 15 % of the step (std): sines at 10, 12, ..., 20 Hz, a whole number of periods
    in every 0.5 s half, so the half means are the trend's exactly, at every rate (sum over N
    samples of exp(2 pi i f n dt) is 0 when f N dt is a whole number and f dt is not). With N = 50
    independent values per half the t-test's bound at 95 % is ``1.677 x 0.15 / sqrt(50) = 3.6 %``
    of the step: every interval passes, the window is settled on every grid. Before the fix the
    t-test counted the samples, N = 500 at 1 kHz, bound ``1.648 x 0.15 / sqrt(500) = 1.1 %``: the
    same window was unsettled at 1 kHz only (kept as the cause: independent=None)."""
    freqs = np.arange(10.0, 21.0, 2.0)
    amp = 0.15 * math.sqrt(2.0 / freqs.size)

    def noise(t):
        return (amp * np.sin(2.0 * np.pi * np.outer(t, freqs) + np.arange(freqs.size))).sum(axis=1)

    settled, literal = [], []
    for fs in RATES:
        t = grid(fs, 3.0) + 1.0  # the default final-value window 1-4 s
        y = 1.0 + 0.06 * (t - 1.0) + noise(t)  # step 1
        s = settledness(t, y, (1.0, 4.0), 1.0, 1.0, 0.1, 0.95, 0.02)
        lit = settledness(t, y, (1.0, 4.0), 1.0, 1.0, 0.1, 0.95, 0.02, independent=None)
        assert s is not None and lit is not None
        assert near(s.drift, 0.03, 1e-9) and near(lit.drift, 0.03, 1e-9), (fs, s.drift, lit.drift)
        settled.append(s.settled)
        literal.append(lit.settled)
    assert settled == [True] * len(RATES)
    assert literal == [True, True, False, False, False]  # 100 Hz: the seed's test, the same as the fix's
    assert INDEPENDENT_INTERVAL == 0.01


# --------------------------------------------------------------------------------------------
# ISO 7401 step steer: a broken run is left out of what it breaks (issue 12, item 6)


def _broken_step_doc(spec, n_broken: int) -> dict:
    runs = [StepRun(s) for s in range(4)]
    sampled = []
    for k, r in enumerate(runs):
        run, sim = r.sample(100)
        if k < n_broken:  # no step: straight ahead throughout (the steering's noise only)
            run.signals["steering_wheel_angle"] = r.noise["steering_wheel_angle"](run.t)
        sampled.append((replace(run, name=f"run{k + 1:02d}", path=Path(f"runs/run{k + 1:02d}.csv")), sim))
    return analysed(ssp, spec, spec.maneuvers[0], [r for r, _ in sampled], [s for _, s in sampled], 100)


def test_a_step_run_without_a_step_is_left_out_named_and_the_others_judged(projects):
    """One of four runs has no step: it is left out of every check (each carries a run-excluded
    warning naming it and the reason), its runs[] entry says why (left_out per signal, no
    levels), and the checks are judged on the other three: the same verdicts and values as the
    maneuver of those three runs alone."""
    spec = projects["step"]
    doc = _broken_step_doc(spec, 1)
    alone = analysed(ssp, spec, spec.maneuvers[0], *_three(), 100)
    first = doc["runs"][0]
    assert first["name"] == "run01" and first["reference_time"] is None
    assert first["levels"] == {"initial": None, "final": None}
    assert set(first["left_out"]) == {"yaw_rate", "lateral_acceleration"}
    assert first["left_out"]["yaw_rate"].startswith("no step found in the steering-wheel angle")
    assert all("left_out" not in r for r in doc["runs"][1:])
    for c, a in zip(doc["checks"], alone["checks"], strict=True):
        assert c["node"] == a["node"] and c["verdict"] == a["verdict"], (c["node"], c["message"])
        assert c["experiment"] == a["experiment"] and c["simulation"] == a["simulation"]
        excluded = [w for w in c["warnings"] if w["code"] == "run-excluded"]
        assert len(excluded) == 1, c["node"]
        assert excluded[0]["message"].startswith("run run01 left out: no step found in the steering-wheel angle")
        assert excluded[0]["message"].endswith("the interval is from the other 3 of 4 runs")


def test_a_step_run_left_out_is_in_the_results_and_the_report(tmp_path):
    """End to end (files, simulation, results document, HTML report): a run file without a step
    is left out with its name, the document is valid and the report is written."""
    spec = synthetic.make_project(tmp_path / "p", n_runs=4)
    path = tmp_path / "p" / "runs" / "run02.csv"
    table = pd.read_csv(path)
    table["SWA"] = np.random.default_rng(2).normal(0.0, 0.1, len(table))  # straight ahead, noise
    table.to_csv(path, index=False, float_format="%.6f")
    doc = validate(load_spec(spec))
    m = doc["maneuvers"][0]
    assert m["error"] is None
    assert [r["name"] for r in m["runs"] if "left_out" in r] == ["run02"]
    assert {c["verdict"] for c in m["checks"]} <= {"PASS", "FAIL"}
    for c in m["checks"]:
        assert any(w["code"] == "run-excluded" and w["message"].startswith("run run02 left out: no step found")
                   for w in c["warnings"]), c["node"]
    assert validate_results(json.loads(results_json(doc))) == []
    write_html(doc, tmp_path / "report.html")
    assert "run02" in (tmp_path / "report.html").read_text()


def _three():
    runs = [StepRun(s) for s in range(1, 4)]
    sampled = [r.sample(100) for r in runs]
    return ([replace(run, name=f"run{k + 2:02d}", path=Path(f"runs/run{k + 2:02d}.csv"))
             for k, (run, _) in enumerate(sampled)], [s for _, s in sampled])


def test_three_of_four_step_runs_without_a_step_are_the_maneuvers_error(projects):
    """Fewer than two runs left: the maneuver is the error, every run and its reason named."""
    with pytest.raises(Exception) as info:
        _broken_step_doc(projects["step"], 3)
    message = info.value.message
    assert message.startswith("maneuver STEP: 3 of 4 runs cannot be analysed and an interval needs at least 2")
    for name in ("run01", "run02", "run03"):
        assert f"run {name} (runs/{name}.csv): no step found in the steering-wheel angle" in message


def test_a_step_signal_without_response_errors_its_own_checks_only(projects):
    """A signal that does not respond in any run (a dead lateral-acceleration sensor: a constant
    plus noise) has undefined metrics: its checks ERROR (or, where the metric is a number, judge
    it), the yaw rate's checks and the runs are untouched."""
    spec = projects["step"]
    runs = [StepRun(s) for s in range(3)]
    sampled = []
    for k, r in enumerate(runs):
        run, sim = r.sample(100)
        run.signals["lateral_acceleration"] = 0.1 + r.noise["lateral_acceleration"](run.t)
        sampled.append((replace(run, name=f"run{k + 1:02d}"), sim))
    doc = analysed(ssp, spec, spec.maneuvers[0], [r for r, _ in sampled], [s for _, s in sampled], 100)
    ok = analysed(ssp, spec, spec.maneuvers[0], *_clean(runs), 100)
    for c, a in zip(doc["checks"], ok["checks"], strict=True):
        if c["signal"] == "yaw_rate":
            assert c["verdict"] == a["verdict"] and c["simulation"] == a["simulation"], c["node"]
    assert all("left_out" not in r for r in doc["runs"])
    assert {c["verdict"] for c in doc["checks"] if c["signal"] == "lateral_acceleration"} <= {"ERROR", "FAIL"}


def _clean(runs: list[StepRun]):
    sampled = [r.sample(100) for r in runs]
    return [replace(run, name=f"run{k + 1:02d}") for k, (run, _) in enumerate(sampled)], [s for _, s in sampled]


# --------------------------------------------------------------------------------------------
# ISO 7401 sine sweep (seed 4.4): FFT ratio, coherence (eq. 4.4-4.9)

SWEEP_CRITERIA = synthetic_sweep.CRITERIA + """\
  - id: C-PEAKF
    verifies: [REQ-1]
    metric: peak_frequency
    signals: [yaw_rate, lateral_acceleration]
    allowance: 10 %
  - id: C-LAG1
    verifies: [REQ-2]
    metric: equivalent_time_lag
    signals: [yaw_rate]
    allowance: 0.02 s
"""
SWEEP_NOISE = {"steering_wheel_angle": math.radians(0.1)}  # outputs: 1 % of their rms (synthetic_sweep)
SWEEP_OUTPUTS = ("yaw_rate", "lateral_acceleration")
SWEEP_MODEL = {"K": 0.31, "wn": 9.5, "zeta": 0.5}
SWEEP_SYSTEMS = {"experiment": synthetic_sweep.TRUE, "simulation": {**synthetic_sweep.TRUE, **SWEEP_MODEL}}
F_COMPARED = np.array([0.25, 0.4, 0.6, 0.8, 1.0, 1.25, 1.5, 1.75])  # Hz, inside the judged band


class SweepRun:
    """A log sweep 0.2 -> 2.5 Hz of 20 +- 2 deg after 3-3.3 s straight, 80 +- 1 km/h (the
    synthetic sweep's draws), ended at a zero of its phase so that it is the same continuous
    signal on every grid; the vehicle (synthetic_sweep.TRUE) and the model (SWEEP_MODEL)
    simulated once at 1 kHz (lsim) and decimated; band-limited noise (steering 0.1 deg, outputs
    1 % of their rms)."""

    def __init__(self, seed: int, delay: float = 0.0, duration: float = 24.0):
        rng = np.random.default_rng([7401, 44, seed])
        t0 = 3.0 + rng.uniform(0.0, 0.3) + delay
        amp = math.radians(20.0 + rng.uniform(-2, 2))
        self.vx = (80.0 + rng.uniform(-1, 1)) / 3.6
        f0, f1 = 0.2, 2.5
        k = f1 / f0
        # the last whole half period: phase(T) = m pi
        m = math.floor(2.0 * f0 * duration / math.log(k) * (k - 1.0))
        length = duration * math.log(1.0 + m * math.log(k) / (2.0 * f0 * duration)) / math.log(k)
        self.t = grid(FINE, 3.3 + duration + 6.0 + delay)
        tau = self.t - t0
        phase = 2.0 * np.pi * f0 * duration / math.log(k) * (k ** (np.clip(tau, 0.0, length) / duration) - 1.0)
        u = np.where((tau >= 0.0) & (tau <= length), amp * np.sin(phase), 0.0)
        self.u = u
        self.r = self._lsim(synthetic_sweep.TRUE, u)
        self.rm = self._lsim({**synthetic_sweep.TRUE, **SWEEP_MODEL}, u)
        rms = float(np.sqrt(np.mean(self.r ** 2)))
        self.sigma = {"steering_wheel_angle": SWEEP_NOISE["steering_wheel_angle"], "yaw_rate": 0.01 * rms,
                      "lateral_acceleration": 0.01 * self.vx * rms}
        self.noise = {s: band_noise(rng, v, NOISE_FMAX) for s, v in self.sigma.items()}
        self.delay = delay

    def _lsim(self, p: dict, u: np.ndarray) -> np.ndarray:
        system = signal.lti([p["K"] * p["wn"] ** 2], [1.0, 2 * p["zeta"] * p["wn"], p["wn"] ** 2])
        return signal.lsim(system, u, self.t)[1]

    def sample(self, fs: int, offset: float = 0.0, name: str = "run") -> tuple[Run, dict]:
        k = FINE // fs
        t = self.t[::k]
        clean = {"steering_wheel_angle": self.u[::k], "yaw_rate": self.r[::k],
                 "lateral_acceleration": self.vx * self.r[::k]}
        sig = {s: y + self.noise[s](t - self.delay) for s, y in clean.items()}
        sig["speed"] = np.full(t.size, self.vx)
        sim = {"yaw_rate": self.rm[::k], "lateral_acceleration": self.vx * self.rm[::k]}
        return Run(name=name, path=Path(f"{name}.csv"), t=t + offset, signals=sig), sim


def frequency_doc(module, spec, runs, fs: int, offset: float = 0.0) -> dict:
    sampled = [r.sample(fs, offset, f"run{k + 1:02d}") for k, r in enumerate(runs)]
    return analysed(module, spec, spec.maneuvers[0], [r for r, _ in sampled], [s for _, s in sampled], fs)


def _curve_at(doc: dict, signal: str, key: str) -> np.ndarray:
    f = np.asarray(doc["curves"]["f"], float)
    return np.interp(F_COMPARED, f, np.asarray(doc["curves"][signal][key], float))


#: Relative error of a run's complex transfer function between grids (module doc): its gain moves by
#: this share, its phase by as many rad.
EPS_H = 0.005


def _peak_halfwidth(system: dict, eps: float) -> float:
    """Half width (Hz) of the frequencies at which the gain of ``system`` is within ``2 eps`` of its
    maximum: where a gain curve known to ``eps`` may have its maximum (module doc)."""
    f = np.linspace(0.05, 5.0, 20001)
    g = synthetic_sweep.gain(f, system["K"], system["wn"], system["zeta"])
    near_max = f[g >= (1.0 - 2.0 * eps) * g.max()]
    return float(max(f[np.argmax(g)] - near_max[0], near_max[-1] - f[np.argmax(g)]))


def assert_frequency_agrees(got: dict, ref: dict, registry, systems: dict, where: str, n_runs: int = 2,
                            time_dt: float = 0.0) -> None:
    """The frequency-response part ``got`` of a coarse grid against ``ref`` of the 1 kHz one
    (module doc): the same runs; the judged band within a coherence bin; each run's complex H within
    EPS_H, so the mean curves within EPS_H (gain) and deg(EPS_H) (phase), the interval bounds within
    ``1 + sqrt(2) coef`` times that (the Student-t half width ``coef s`` with ``coef = t(0.975, n - 1)
    / sqrt(n)`` takes the difference of the runs: their std moves by up to ``sqrt(2) EPS_H |H|``; the
    phase's half width ``arcsin(h / |H|)`` by that over cos(30 deg), its small-angle limit); the
    characteristic values alike, a peak frequency within the band where the gain is within
    ``2 EPS_H`` of its peak (`_peak_halfwidth`) plus a bin of each grid, time lags within ``time_dt``."""
    assert [r.get("left_out") for r in got["runs"]] == [r.get("left_out") for r in ref["runs"]], where
    assert [c["node"] for c in got["checks"] if c["verdict"] == "ERROR"] == [], where
    coef = float(stats.t.ppf(0.975, n_runs - 1)) / math.sqrt(n_runs)
    widen = 1.0 + math.sqrt(2.0) * coef
    eps_deg = math.degrees(EPS_H)
    bins = grid_step(got["curves"]["f"]) + grid_step(ref["curves"]["f"])
    for s in SWEEP_OUTPUTS:
        coh = grid_step(got["curves"][s]["coherence"]["f"]) + grid_step(ref["curves"][s]["coherence"]["f"])
        np.testing.assert_allclose(got["curves"][s]["usable_band"], ref["curves"][s]["usable_band"],
                                   atol=coh, rtol=0, err_msg=f"{where} {s} judged band")
        mean = _curve_at(ref, s, "experiment_gain_mean")
        for gain_key, phase_key, tol in (("experiment_gain_mean", "experiment_phase_mean", 1.0),
                                         ("simulation_gain", "simulation_phase", 1.0),
                                         ("experiment_gain_lower", "experiment_phase_lower", widen),
                                         ("experiment_gain_upper", "experiment_phase_upper", widen)):
            scale = _curve_at(ref, s, gain_key) if tol == 1.0 else mean
            np.testing.assert_array_less(np.abs(_curve_at(got, s, gain_key) - _curve_at(ref, s, gain_key)),
                                         tol * EPS_H * scale + 1e-12, err_msg=f"{where} {s} {gain_key}")
            phase_tol = eps_deg * (1.0 if tol == 1.0 else widen / math.cos(math.radians(30.0)))
            np.testing.assert_array_less(np.abs(_curve_at(got, s, phase_key) - _curve_at(ref, s, phase_key)),
                                         phase_tol, err_msg=f"{where} {s} {phase_key}")
    gv, rv = _step_values(got), _step_values(ref)
    assert gv.keys() == rv.keys()
    for key, want in rv.items():
        have = gv[key]
        if want is None or have is None:
            assert have is None and want is None, (where, key, have, want)
            continue
        definition = registry[_metric_name(key[3])]
        if definition.kind == "time":
            assert near(have, want, time_dt), (where, key, have, want)
        elif definition.unit == "Hz":
            assert near(have, want, _peak_halfwidth(systems[key[1]], EPS_H) + bins), (where, key, have, want)
        elif definition.unit == "deg":
            assert near(have, want, eps_deg), (where, key, have, want)
        elif definition.unit == "s":  # equivalent time lag: -phase / (360 deg f0), f0 = 1 Hz
            assert near(have, want, eps_deg / 360.0), (where, key, have, want)
        else:
            assert near(have / want, 1.0, EPS_H), (where, key, have, want)


@SETTINGS
@given(seed=st.integers(0, 2**16), delay=DELAYS, offset=OFFSETS)
def test_sine_sweep_frequency_response_is_the_same_at_every_rate_and_shift(projects, seed, delay, offset):
    """Two sweeps: the same runs analysed, the same judged bands (one coherence bin), the averaged
    gain and phase curves with their intervals at the same frequencies, and every characteristic
    value per run and of the averaged transfer functions, on every grid, delayed and with
    shifted time stamps."""
    spec = projects["sweep"]
    registry = _registry("sweep")
    ref = frequency_doc(swp, spec, [SweepRun(seed), SweepRun(seed + 1)], FINE)
    runs = [SweepRun(seed, delay), SweepRun(seed + 1, delay)]
    for fs in RATES:
        got = frequency_doc(swp, spec, runs, fs, offset)
        assert_frequency_agrees(got, ref, registry, SWEEP_SYSTEMS, f"{fs} Hz")


def _registry(name: str):
    if name == "sweep":
        from vdspec.maneuvers.sine_sweep import plugin
    else:
        from vdspec.maneuvers.random_steer import plugin
    return plugin.metrics()


# --------------------------------------------------------------------------------------------
# ISO 7401 random steer (seed 4.4, H1 by Welch)

RANDOM_MODEL = {"K": 5.1, "wn": 9.5, "zeta": 0.55}
RANDOM_SYSTEMS = {"experiment": synthetic_random.TRUE, "simulation": {**synthetic_random.TRUE, **RANDOM_MODEL}}


class RandomRun:
    """Random steering as a sum of 40 sines of random frequency in 0.05-2 Hz (1.5 deg rms
    road-wheel angle, synthetic_random's level), 25 m/s, 60 s (about ten 10.24 s H1 segments at
    50 % overlap); the vehicle (synthetic_random.TRUE)
    and the model (RANDOM_MODEL): the exact steady-state response to each sine (gain and phase of
    K wn^2 / (s^2 + 2 zeta wn s + wn^2) at its frequency), a function of continuous time;
    band-limited output noise of 1 % of the rms."""

    def __init__(self, seed: int, duration: float = 60.0):
        rng = np.random.default_rng([7401, 45, seed])
        n = 40
        self.f = rng.uniform(0.05, 2.0, n)
        self.phase = rng.uniform(0.0, 2.0 * np.pi, n)
        self.amp = math.radians(1.5) * math.sqrt(2.0 / n)
        self.duration = duration
        self.vx = 25.0
        p = synthetic_random.TRUE
        rms = self.amp * math.sqrt(n / 2.0) * float(np.sqrt(np.mean(np.abs(self._h(p)) ** 2)))
        self.sigma = {"yaw_rate": 0.01 * rms, "lateral_acceleration": 0.01 * self.vx * rms}
        self.noise = {s: band_noise(rng, v, NOISE_FMAX) for s, v in self.sigma.items()}

    def _h(self, p: dict) -> np.ndarray:
        s = 2j * np.pi * self.f
        return p["K"] * p["wn"] ** 2 / (s ** 2 + 2 * p["zeta"] * p["wn"] * s + p["wn"] ** 2)

    def sample(self, fs: int, delay: float = 0.0, offset: float = 0.0, name: str = "run") -> tuple[Run, dict]:
        t = grid(fs, self.duration)
        tp = t - delay
        arg = 2.0 * np.pi * np.outer(tp, self.f) + self.phase
        sin, cos = np.sin(arg), np.cos(arg)

        def response(h: np.ndarray) -> np.ndarray:  # sum of amp |h| sin(arg + angle(h))
            return sin @ (self.amp * h.real) + cos @ (self.amp * h.imag)

        r = response(self._h(synthetic_random.TRUE))
        rm = response(self._h({**synthetic_random.TRUE, **RANDOM_MODEL}))
        sig = {"road_wheel_angle": sin @ np.full(self.f.size, self.amp), "yaw_rate": r + self.noise["yaw_rate"](tp),
               "lateral_acceleration": self.vx * r + self.noise["lateral_acceleration"](tp),
               "speed": np.full(t.size, self.vx)}
        return (Run(name=name, path=Path(f"{name}.csv"), t=t + offset, signals=sig),
                {"yaw_rate": rm, "lateral_acceleration": self.vx * rm})


def random_doc(spec, runs, fs: int, delay: float = 0.0, offset: float = 0.0) -> dict:
    sampled = [r.sample(fs, delay, offset, f"run{k + 1:02d}") for k, r in enumerate(runs)]
    return analysed(rsp, spec, spec.maneuvers[0], [r for r, _ in sampled], [s for _, s in sampled], fs)


@SETTINGS
@given(seed=st.integers(0, 2**16), delay=DELAYS, offset=OFFSETS)
def test_random_steer_frequency_response_is_the_same_at_every_rate_and_shift(projects, seed, delay, offset):
    """Two random-steer runs: the same judged bands, H1 gain and phase with their intervals at the
    same frequencies, the steady-state gain and the time lag (within one coarse sample), on every
    grid, delayed and with shifted time stamps (the H1 segments, ``analysis.segment`` in seconds,
    meet the signal at another phase: the Welch averages differ by the noise's share only)."""
    spec = projects["random"]
    registry = _registry("random")
    runs = [RandomRun(seed), RandomRun(seed + 1)]
    ref = random_doc(spec, runs, FINE, delay)
    for fs in RATES:
        got = random_doc(spec, runs, fs, delay, offset)
        assert_frequency_agrees(got, ref, registry, RANDOM_SYSTEMS, f"{fs} Hz", time_dt=1.0 / fs)


# --------------------------------------------------------------------------------------------
# the bundled runs (100 Hz files), resampled by the loader (linear interpolation) to every rate


def _bundled(spec_name: str, maneuver_id: str):
    spec = load_spec(ROOT / "requirements" / spec_name)
    return next(m for m in spec.maneuvers if m.id == maneuver_id)


def test_the_bundled_step_runs_are_accepted_and_settled_alike_at_every_rate():
    """STEP-70's runs on every grid: every run's step found (all rates). From 100 Hz up (the loader
    interpolates the 100 Hz samples linearly, so every such grid holds the files' polyline) the
    reference time within one sample of the coarser grid of the 100 Hz one, the initial level
    within half the steering's noise (data README: 0.1 deg), the final level within the range of
    the hold's 1 s means (the hand wheel wobbles: the first steady interval after the step may be
    another stretch of the hold; the 50 % level moves by half that, the reference time by
    a fraction of a ms), and the measured outputs' final-value
    windows settled or not alike (settle.py: with the seed's literal count of independent values
    the bounds narrowed with sqrt(rate)). 50 Hz takes every other sample of white 100 Hz noise,
    another signal (its noise aliased): there the first steady interval after the step, a
    statistical decision, may be another stretch of the hold (a final level 0.3 deg off)."""
    m = _bundled("compact_car.yaml", "STEP-70")
    a = dict(m.analysis)
    ss = a["steady_state"]
    ref: dict = {}
    for fs in RATES:
        dt = 1.0 / fs
        for run in load_runs(m, dt):
            p = ssp.prepare_run(run, {**a, "sample_time": dt})
            settled = []
            for s in STEP_OUTPUTS:
                g = np.arange(math.ceil(-1.0 / dt), math.floor(4.0 / dt) + 1) * dt
                g = g[(p.reference_time + g >= run.t[0]) & (p.reference_time + g <= run.t[-1])]
                y = np.interp(p.reference_time + g, run.t, run.signals[s])
                step = span_mean(g, y, p.spans.final) - span_mean(g, y, p.spans.initial)
                result = settledness(g, y, p.spans.final, step, ss["window"], ss["increment"], ss["confidence"],
                                     a["settle_tolerance"])
                assert result is not None
                settled.append(result.settled)
            if fs < 100:
                continue  # accepted (prepare_run did not raise); the values: see the docstring
            want = ref.setdefault(run.name, (p, settled))
            where = (fs, run.name)
            assert near(p.reference_time, want[0].reference_time, dt), (where, p.reference_time)
            assert near(p.initial_level, want[0].initial_level, 0.5 * math.radians(0.1)), where
            # the first steady interval after the step is a statistical decision (module doc of
            # steady_state): on a held hand wheel that wobbles it may be another stretch of the
            # hold, so the final level lies within the range of the hold's 1 s means
            hold = (run.t >= p.reference_time + 0.5) & (run.t <= p.reference_time + 4.0)
            k = int(round(1.0 / dt))
            means = np.convolve(run.signals["steering_wheel_angle"][hold], np.ones(k) / k, "valid")
            assert near(p.final_level, want[0].final_level, float(np.ptp(means))), (where, np.ptp(means))
            assert settled == want[1], where


def test_the_bundled_sweep_runs_are_cut_alike_at_every_rate():
    """SWEEP-80's runs on every grid: every run's effective span found (all rates), and from 100
    Hz up (the files' polyline) within one sample of the coarser grid of the 100 Hz one. At 50 Hz
    the end is the first zero crossing of the straight-ahead noise after the last lobe, of
    another sampling of white noise (up to 72 ms later, in the margin)."""
    from vdspec.signals.spectral import effective_span

    m = _bundled("compact_car.yaml", "SWEEP-80")
    ref: dict = {}
    for fs in RATES:
        for run in load_runs(m, 1.0 / fs):
            span = effective_span(run.t, run.signals["steering_wheel_angle"], float(m.analysis["min_lobe"]))
            if fs < 100:
                continue
            want = ref.setdefault(run.name, span)
            np.testing.assert_allclose(span, want, atol=1.0 / fs, rtol=0, err_msg=f"{fs} Hz {run.name}")
