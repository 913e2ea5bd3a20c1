"""Throughput of the ISO 7401 step-steer analysis (issue 9), in channel-samples per CPU second.

    .venv/bin/python benchmarks/bench_step_analysis.py [--repeat 3]

Figure: value = (sum over runs of N_i x C) / CPU seconds, with N_i the time points of run i on
the analysis grid (the run resampled to ``sample_time``) and C the number of channels of the
maneuver (6 in the example, the issue's "x6 for channel-samples": steering-wheel angle, yaw rate,
lateral acceleration and speed measured, yaw rate and lateral acceleration simulated). CPU seconds
(`time.process_time`, min of the repeats) = the plug-in's whole analysis, from the loaded runs to
the maneuver's results dict, measured and simulated both, with the files already read
(`load_analysed_runs` patched to return the runs read beforehand) and the simulations already
computed (a stand-in `Simulator` handing out outputs made beforehand with the example's FMU).
The maneuver is STEP-70 of requirements/compact_car.yaml (9 runs); the second figure is the
same on 10x the runs (each run replicated 10 times), whose per-sample rate must stay the same
(linear cost). Anchor: one numpy pass over the same channel arrays
(``np.abs(np.diff(x)).max()`` per channel and run), measured in the same process run.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path
from unittest import mock

from analysis_inputs import Precomputed, cpu_times, example_inputs

ROOT = Path(__file__).resolve().parents[1]
MANEUVER = "STEP-70"
CHANNELS = 6  # the channel count of the example's step maneuver
TARGET = 10e6


def _replicated(runs, sims, times: int):
    """``times`` copies of every run (new objects, same arrays) and their simulations."""
    from dataclasses import replace

    out_runs, out_sims = [], []
    for k in range(times):
        for r, s in zip(runs, sims, strict=True):
            out_runs.append(replace(r, name=f"{r.name}_{k}"))
            out_sims.append(s)
    return out_runs, out_sims


def _analysis_seconds(spec, maneuver, runs, sims, repeat: int) -> list[float]:
    from vdspec.maneuvers.step_steer import pipeline

    simulator = Precomputed(runs, sims)

    def run() -> None:
        with mock.patch.object(pipeline, "load_analysed_runs", lambda *_a, **_k: runs):
            part = pipeline.analyse(spec, maneuver, simulator)
        assert part["checks"], "no checks"

    run()  # warm-up (imports, caches)
    return cpu_times(run, repeat)


def _anchor_seconds(runs, sims, repeat: int) -> list[float]:
    import numpy as np

    arrays = [v for r, s in zip(runs, sims, strict=True) for v in (*r.signals.values(), *s.values())]

    def run() -> None:
        for x in arrays:
            np.abs(np.diff(x)).max()

    run()
    return cpu_times(run, repeat)


def measure(repeat: int = 3) -> list[dict]:
    spec, maneuver, runs, sims = example_inputs(MANEUVER)
    figures = []
    for times in (1, 10):
        rs, ss = _replicated(runs, sims, times) if times > 1 else (runs, sims)
        samples = sum(r.t.size for r in rs) * CHANNELS
        cpu = _analysis_seconds(spec, maneuver, rs, ss, repeat)
        # the anchor's pass over the same arrays, scaled to the figure's channel-sample count
        anchor_cpu = _anchor_seconds(rs, ss, max(repeat, 5))
        value, anchor = samples / min(cpu), samples / min(anchor_cpu)
        figures.append({
            "figure": f"step-steer analysis ({MANEUVER}, {len(rs)} runs), channel-samples/s/core",
            "value": value,
            "unit": "channel-samples/s",
            "anchor": "one numpy pass (np.abs(np.diff(x)).max()) over the same channel arrays",
            "anchor_value": anchor,
            "ratio": value / anchor,
            "target": ">= 10 M channel-samples/s/core",
            "ok": value >= TARGET,
            "min": min(cpu),
            "median": statistics.median(cpu),
            "runs": len(rs),
            "channel_samples": samples,
        })
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    figures = measure(args.repeat)
    for f in figures:
        print(f"{f['figure']}: {f['value'] / 1e6:.2f} M {f['unit']} (CPU min {1e3 * f['min']:.1f} ms, median "
              f"{1e3 * f['median']:.1f} ms, {f['channel_samples']} channel-samples); anchor "
              f"{f['anchor_value'] / 1e6:.0f} M ({f['anchor']}); ratio {f['ratio']:.4f}; "
              f"target {f['target']}: {'ok' if f['ok'] else 'NOT MET'}")
    one, ten = figures
    print(f"10x runs: CPU time ratio {ten['min'] / one['min']:.2f}x (linear: 10x)")


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    main()
