"""Throughput of the double-lane-change analysis (issue 9, row "lane-change analysis").

    .venv/bin/python benchmarks/bench_lane_change.py [--repeat 3] [--validate]

Figure: value = (sum over runs of N_i x C) / CPU seconds, N_i = time points of run i on the
analysis grid, C = number of channels mapped in the maneuver (``maneuver.channels``, the time
included: 5 for DLC-60). CPU seconds (`time.process_time`, min of repeats) = the plug-in's whole
analysis, `vdspec.maneuvers.lane_change.pipeline.analyse`, from the loaded runs to the
maneuver's results dict, measured and simulated both, with the files already read and the
simulations already computed: the loader is patched to return the runs read beforehand and
the simulator is a stand-in that hands back the precomputed outputs (as in
tests/test_sample_rate_invariance_frequency_and_step.py). Example: requirements/compact_car.yaml,
maneuver DLC-60 (8 runs). The same is measured with 10x the runs (each run repeated 10 times,
same simulations): the time ratio must stay linear (<= 11x).

Anchor: one numpy pass over the same channel arrays, ``np.abs(np.diff(x)).max()`` per channel
and run, measured in the same process run, in the same unit. Target: >= 3 M
channel-samples/s/core. Each figure's ``min``/``median`` are the CPU seconds of the repeats
(the value is from the minimum).

``--validate`` also prints the older table: wall time of `validate()` on the synthetic project of
the tests (tests/synthetic_lane_change.py) with 6, 12 and 24 runs (reading and a Python model
included).
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import tempfile
import time
from pathlib import Path
from unittest import mock

import numpy as np
from analysis_inputs import Precomputed, cpu_times, example_inputs

ROOT = Path(__file__).resolve().parents[1]
MANEUVER = "DLC-60"
TARGET = 3e6


def _figure(name: str, samples: int, cpu: list[float], anchor: list[float], extra: str = "") -> dict:
    value = samples / min(cpu)
    anchor_value = samples / min(anchor)
    return {"figure": name + extra, "value": value, "unit": "channel-samples/s/core",
            "anchor": "one numpy pass over the same channel arrays (np.abs(np.diff(x)).max() per channel)",
            "anchor_value": anchor_value, "ratio": value / anchor_value,
            "target": ">= 3 M channel-samples/s/core", "ok": value >= TARGET,
            "min": min(cpu), "median": statistics.median(cpu), "min_median_unit": "CPU s of the analysis"}


def measure(repeat: int = 3) -> list[dict]:
    """The lane-change figures (module doc): the example's runs, and 10x the runs."""
    from vdspec.maneuvers.lane_change import pipeline

    spec, maneuver, runs, sims = example_inputs(MANEUVER)
    channels = len(maneuver.channels)
    figures = []
    times = {}
    for factor in (1, 10):
        copies = [dataclasses.replace(r) for _ in range(factor) for r in runs]
        simulator = Precomputed(copies, sims * factor)
        samples = sum(c.t.size for c in copies) * channels
        arrays = [a for c in copies for a in (c.t, *c.signals.values())]

        def analysis(copies=copies, simulator=simulator):
            with mock.patch.object(pipeline, "load_analysed_runs", lambda *_a, **_k: copies):
                return pipeline.analyse(spec, maneuver, simulator)

        def anchor(arrays=arrays):
            for x in arrays:
                np.abs(np.diff(x)).max()

        doc = analysis()  # warm-up, and the check that the analysis works
        assert len(doc["runs"]) == len(copies) and doc["checks"], "the analysis failed"
        cpu = cpu_times(analysis, repeat)
        times[factor] = min(cpu)
        what = f"lane-change analysis ({MANEUVER}, {len(copies)} runs x {channels} channels)"
        figures.append(_figure(what, samples, cpu, cpu_times(anchor, max(repeat, 20))))
    scale = times[10] / times[1]
    figures.append({"figure": f"lane-change analysis, 10x the runs ({MANEUVER}): CPU time ratio",
                    "value": scale, "unit": "x", "anchor": "10x (linear)", "anchor_value": 10.0,
                    "ratio": scale / 10.0, "target": "<= 11x", "ok": scale <= 11.0})
    return figures


def _print(figures: list[dict]) -> None:
    for f in figures:
        if f["unit"] == "x":
            print(f"{f['figure']}: {f['value']:.2f}x (target {f['target']}) {'ok' if f['ok'] else 'NOT MET'}")
            continue
        print(f"{f['figure']}: {f['value'] / 1e6:.3f} M {f['unit']} (CPU min {f['min']:.3f} s, median "
              f"{f['median']:.3f} s); anchor {f['anchor_value'] / 1e6:.1f} M; ratio {f['ratio']:.4f}; "
              f"target {f['target']} {'ok' if f['ok'] else 'NOT MET'}")


def _validate_table(repeat: int) -> None:
    sys.path.insert(0, str(ROOT / "tests"))
    import synthetic_lane_change as slc

    from vdspec.results import validate
    from vdspec.spec import load_spec

    print(f"{'runs':>5} {'best of ' + str(repeat):>12}  per run  (validate(), wall time)")
    for n in (6, 12, 24):
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            slc.write_runs(folder / "runs", n_runs=n)
            spec_path = slc.make_project(folder, runs_from=folder / "runs")
            best = float("inf")
            for _ in range(repeat):
                start = time.perf_counter()
                doc = validate(load_spec(spec_path))
                best = min(best, time.perf_counter() - start)
            m = doc["maneuvers"][0]
            assert m["error"] is None and len(m["runs"]) == n, (m["error"], len(m["runs"]))
            print(f"{n:>5} {best:>10.2f} s  {1000 * best / n:.0f} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--validate", action="store_true", help="also the validate() table of the synthetic project")
    args = parser.parse_args()
    _print(measure(args.repeat))
    if args.validate:
        _validate_table(args.repeat)


if __name__ == "__main__":
    main()
