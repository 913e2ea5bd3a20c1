"""Sine-sweep frequency-response processing: time per run for 24 sweeps of 30 s (the seed's
12 minutes, 4.4.3), and the analytic accuracy quoted in vdspec/maneuvers/sine_sweep/README.md.

    .venv/bin/python benchmarks/bench_spectral.py [--repeat 5]

Timing: per run, effective_span + cut_run (1 s margins) + sweep_window ("sweep") + FFT
ratio of yaw rate and lateral acceleration + coherence of both (mscohere defaults), then the average and
intervals of the 24 runs (eq. 4.6-4.9). Model simulation is not timed.

Accuracy: the linear single-track model of tests/test_spectral.py (closed form, lsim at 100 Hz),
max over 0.2-2 Hz of the gain error (relative) and the phase error (deg), against the closed
form and against the exact sampled-data system (the estimator alone). No assertion: numbers for
people, not a timed test.

`measure()` (also printed first when run alone; benchmarks/run.py imports it), issue 9's figure
"sine-sweep analysis (FFT and H1 with coherence)":

    value = (sum over runs of N_i x C) / CPU seconds

N_i = time points of run i on the analysis grid, C = number of channels mapped in the maneuver
(``len(maneuver.channels)``, the time column included: 5 for SWEEP-80); CPU seconds
(time.process_time, min of the repeats) = the plug-in's whole analysis, ``pipeline.analyse``
from the loaded runs to the maneuver's results dict, measured and simulated both, with the files
already read (``load_analysed_runs`` patched to return the runs read beforehand) and the
simulations already computed (a stand-in Simulator returning the outputs simulated beforehand).
Example: requirements/compact_car.yaml, maneuver SWEEP-80 (24 runs); also 10x the runs (the same
runs repeated: the cost should be linear). Anchor: one numpy rfft pass over the same channel
arrays (every run's C arrays, each its own length), measured in the same run.
Target: >= 10 M channel-samples/s/core.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from analysis_inputs import Precomputed, cpu_times, example_inputs  # noqa: E402
from test_spectral import (  # noqa: E402
    DT,
    closed_form,
    random_steer,
    sampled_truth,
    simulate,
    sweep_input,
)

from vdspec.signals.spectral import (  # noqa: E402
    coherence,
    cut_run,
    effective_span,
    gain_phase_intervals,
    h1_estimate,
    transfer_functions,
)

N_RUNS = 24
MANEUVER = "SWEEP-80"
TARGET = 10e6  # channel-samples/s/core


def make_runs(noise: bool, seed: int = 0):
    rng = np.random.default_rng(seed)
    t = np.arange(round(36.0 / DT) + 1) * DT
    u0 = sweep_input(t)
    r0, ay0 = simulate(t, u0)
    runs = []
    for _ in range(N_RUNS):
        a = rng.uniform(0.9, 1.1) if noise else 1.0
        u, r, ay = a * u0, a * r0, a * ay0
        if noise:
            u = u + rng.normal(0, math.radians(0.3), t.size)
            r = r + rng.normal(0, 0.05 * np.std(r0), t.size)
            ay = ay + rng.normal(0, 0.05 * np.std(ay0), t.size)
        runs.append((t, u, r, ay))
    return runs


def process(runs):
    cut = {"r": [], "ay": []}
    for t, u, r, ay in runs:
        span = effective_span(t, u)
        tc, (uc, rc, ac) = cut_run(t, span, u, r, ay, margin=1.0)
        cut["r"].append((tc, uc, rc))
        cut["ay"].append((tc, uc, ac))
        coherence(tc, uc, rc)
        coherence(tc, uc, ac)
    out = {}
    for name, rs in cut.items():
        f, Hs = transfer_functions(rs, window="sweep")  # sweep_window from each run's span
        out[name] = (f, Hs, gain_phase_intervals(Hs))
    return out


def timing(repeat: int) -> None:
    runs = make_runs(noise=True)
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        process(runs)
        best = min(best, time.perf_counter() - start)
    n = runs[0][0].size
    print(f"{N_RUNS} sweeps of 30 s (+ lead/tail, {n} samples at {1 / DT:g} Hz), 2 outputs:")
    print(f"  total {best * 1e3:.1f} ms, {best / N_RUNS * 1e3:.2f} ms per run")


def errors(f, H, k, band=(0.2, 2.0)):
    b = (f >= band[0]) & (f <= band[1])
    hc, hd = closed_form(f[b])[k], sampled_truth(f[b])[k]
    def gp(ref):
        return (np.max(np.abs(np.abs(H[b]) / np.abs(ref) - 1)),
                np.max(np.abs(np.angle(H[b] / ref, deg=True))))
    return gp(hc), gp(hd)


def accuracy() -> None:
    print("analytic errors, max over 0.2-2 Hz: gain (relative), phase (deg)")
    print(f"  {'case':<46} {'output':<4} {'vs closed form':>22} {'vs sampled system':>22}")

    def row(case, name, e):
        (gc, pc), (gd, pd) = e
        print(f"  {case:<46} {name:<4} {gc:>10.2e} {pc:>9.4f}deg {gd:>10.2e} {pd:>9.4f}deg")

    for noise in (False, True):
        runs = make_runs(noise=noise)
        res = process(runs)
        label = "24 sweeps, noise, averaged" if noise else "sweep, noise-free"
        for k, name in enumerate(("r", "ay")):
            f, Hs, _ = res[name]
            row(label + ", composite Hann", name, errors(f, Hs.mean(axis=0), k))
    t = runs[0][0]
    u0 = sweep_input(t)
    r0, ay0 = simulate(t, u0)
    span = effective_span(t, u0)
    for k, (name, y) in enumerate((("r", r0), ("ay", ay0))):
        tc, (uc, yc) = cut_run(t, span, u0, y, margin=1.0)
        f, Hs = transfer_functions([(tc, uc, yc)], window=None, n_fft=8192)
        row("sweep, noise-free, rectangular, 8192 pts", name, errors(f, Hs[0], k))
        # the seed taken literally: input and output cut at the zero crossings, zeros beyond
        tc, (uc, yc) = cut_run(t, span, u0, y, margin=0.0)
        f, Hs = transfer_functions([(tc, uc, yc)], n_fft=8192)
        row("sweep, output cut at last zero crossing", name, errors(f, Hs[0], k))
    ts, us, (rs, ays) = random_steer()
    rng = np.random.default_rng(9)
    for k, (name, y) in enumerate((("r", rs), ("ay", ays))):
        for lvl in (0.0, 0.05):
            yy = y + rng.normal(0, lvl * np.std(y), y.size)
            f, H, _ = h1_estimate(ts, us, yy, 2048)
            row(f"random steer 300 s, H1 2048, noise {lvl:g}", name,
                errors(f, H, k, band=(0.1, 2.5)))


def measure(repeat: int = 3) -> list[dict]:
    """Issue 9's sine-sweep figure (module docstring) for the example's runs and 10x them."""
    from dataclasses import replace
    from unittest import mock

    from vdspec.maneuvers.sine_sweep import pipeline

    spec, maneuver, runs, sims = example_inputs(MANEUVER)
    n_channels = len(maneuver.channels)
    out = []
    for times in (1, 10):
        rs = [replace(r, name=f"{r.name}.{k}") for k in range(times) for r in runs]
        ss = sims * times
        samples = sum(r.t.size for r in rs) * n_channels
        arrays = [a for r in rs for a in (r.t, *r.signals.values())]  # the time column and every signal

        def analysis(rs=rs, ss=ss):
            with mock.patch.object(pipeline, "load_analysed_runs", lambda *_a, **_k: rs):
                pipeline.analyse(spec, maneuver, Precomputed(rs, ss))

        def anchor(arrays=arrays):
            for a in arrays:
                np.fft.rfft(a)

        analysis()  # warm: imports, first-call costs
        cpu = cpu_times(analysis, repeat)
        base = cpu_times(anchor, max(repeat, 5))
        value = samples / min(cpu)
        anchor_value = samples / min(base)
        out.append({
            "figure": f"sine-sweep analysis (FFT and H1 with coherence), {MANEUVER} "
                      f"{len(rs)} runs x {n_channels} channels",
            "value": value, "unit": "channel-samples/s/core",
            "anchor": "one numpy rfft pass over the same channel arrays",
            "anchor_value": anchor_value, "ratio": value / anchor_value,
            "target": ">= 10 M channel-samples/s/core", "ok": value >= TARGET,
            "min": min(cpu), "median": float(np.median(cpu)), "cpu_s": cpu,
            "samples": samples,
        })
    return out


def print_figures(figures: list[dict]) -> None:
    for d in figures:
        print(f"{d['figure']}: {d['value'] / 1e6:.2f} M {d['unit']} (CPU min {d['min'] * 1e3:.1f} ms, "
              f"median {d['median'] * 1e3:.1f} ms); anchor {d['anchor']}: {d['anchor_value'] / 1e6:.1f} M, "
              f"ratio {d['ratio']:.3f}; target {d['target']}: {'ok' if d['ok'] else 'NOT MET'}")
    if len(figures) == 2:
        print(f"  10x runs, CPU time ratio {figures[1]['min'] / figures[0]['min']:.2f}x")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print_figures(measure(args.repeat))
    timing(args.repeat)
    accuracy()


if __name__ == "__main__":
    main()
