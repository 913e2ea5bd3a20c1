"""Benchmark: ``vdspec run`` on the bundled example with 10x the runs and with 10x the sample rate
(issue 9: both time ratios <= 11x, i.e. linear).

    .venv/bin/python benchmarks/bench_scaling.py [--repeat 3]

Three copies of the example project in a temporary folder (the models and the FMU linked, the
spec copied), each run by ``vdspec run --no-cache --executor serial`` in a child process, its CPU
seconds (``bench_run.run_cpu``):

* baseline: the example's runs as they are;
* 10x runs: every run file copied ten times (``run01_0.csv`` ... ``run01_9.csv``, each with its
  own number of trailing newlines, as identical files are refused; the spec's globs match them
  all, so every maneuver has ten times its runs: simulated, analysed, reported);
* 10x sample rate: every 100 Hz run (step, sweep, lane change, sine with dwell) resampled to
  1 kHz by linear interpolation and ``options.sample_time: 0.001 s`` (the steady-state circular
  runs keep their 25 Hz files and their own ``sample_time: 0.04 s``), so the grid, the FMU's
  steps and every analysed series are ten times longer.

Ratios against the baseline, measured in the same run: min of ``--repeat`` for the baseline, the
scaled cases once each by default (they take ten times as long; ``--repeat-scaled``). No
assertion: numbers for people.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_run import SPEC, run_cpu  # noqa: E402

FAST = ("step_70kph", "sine_sweep_80kph", "lane_change_60kph", "sine_with_dwell_80kph")


def _project(tmp: Path, data_files) -> Path:
    """A copy of the example under ``tmp``: the spec copied, models and build linked, the data
    written by ``data_files(source_dir, target_dir)`` for every data folder."""
    (tmp / "requirements").mkdir(parents=True)
    for name in ("models", "build"):
        (tmp / name).symlink_to(ROOT / name)
    for src in sorted((ROOT / "data").rglob("*")):
        if src.is_dir() and any(p.suffix == ".csv" for p in src.iterdir()):
            target = tmp / "data" / src.relative_to(ROOT / "data")
            target.mkdir(parents=True, exist_ok=True)
            data_files(src, target)
    spec = tmp / "requirements" / SPEC.name
    spec.write_text(SPEC.read_text())
    return spec


def _copied(copies: int):
    """Every run file ``copies`` times; copy k ends in k extra newlines (the same samples in a file
    of its own content: identical files are refused as repeats, ``check_duplicate_runs``)."""
    def write(src: Path, target: Path) -> None:
        for f in sorted(src.iterdir()):
            if f.suffix != ".csv":
                continue
            if copies == 1:
                (target / f.name).symlink_to(f)
                continue
            data = f.read_bytes()
            for k in range(copies):
                (target / f"{f.stem}_{k}{f.suffix}").write_bytes(data + b"\n" * k)
    return write


def _resampled(factor: int):
    import numpy as np
    import pandas as pd

    def write(src: Path, target: Path) -> None:
        for f in sorted(src.iterdir()):
            if f.suffix != ".csv":
                continue
            if src.name not in FAST:
                (target / f.name).symlink_to(f)
                continue
            frame = pd.read_csv(f, comment="#")
            if "t" not in frame.columns:  # not a run (sine_with_dwell_80kph/amplitudes.csv)
                (target / f.name).symlink_to(f)
                continue
            t = frame["t"].to_numpy(float)
            grid = t[0] + (t[1] - t[0]) / factor * np.arange((t.size - 1) * factor + 1)
            out = {"t": grid}
            for col in frame.columns:
                if col != "t":
                    out[col] = np.interp(grid, t, frame[col].to_numpy(float))
            pd.DataFrame(out).to_csv(target / f.name, index=False, float_format="%.9g")
    return write


def measure(repeat: int = 3, repeat_scaled: int = 1) -> list[dict]:
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        base = run_cpu(repeat, _project(tmp_path / "base", _copied(1)))
        runs = run_cpu(repeat_scaled, _project(tmp_path / "runs", _copied(10)))
        spec = _project(tmp_path / "rate", _resampled(10))
        spec.write_text(spec.read_text().replace("  sample_time: 0.01 s", "  sample_time: 0.001 s", 1))
        rate = run_cpu(repeat_scaled, spec)
    figures = []
    for name, values in (("10x runs", runs), ("10x sample rate (1 kHz)", rate)):
        ratio = min(values) / min(base)
        figures.append({
            "figure": f"vdspec run example, {name}: CPU time ratio", "value": min(values), "unit": "s",
            "min": min(values), "median": statistics.median(values),
            "anchor": "the example as it is (same run)", "anchor_value": min(base),
            "anchor_median": statistics.median(base), "ratio": ratio, "target": "<= 11x", "ok": ratio <= 11.0,
        })
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--repeat-scaled", type=int, default=1)
    args = parser.parse_args()
    for f in measure(args.repeat, args.repeat_scaled):
        print(f"{f['figure']}: {f['value']:.2f} s / {f['anchor_value']:.2f} s = {f['ratio']:.2f}x, "
              f"target {f['target']}")


if __name__ == "__main__":
    main()
