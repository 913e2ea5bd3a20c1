"""Wall time of the double-lane-change analysis and how it scales with the number of runs.

    .venv/bin/python benchmarks/bench_lane_change.py [--repeat 3]

Builds the synthetic lane-change project of the tests (tests/synthetic_lane_change.py: 12 s
runs at 100 Hz, a Python model) with 6, 12 and 24 runs and times `validate()` (read, points
and split per run, simulate, per-run metrics, averages per half, 32 checks). The per-run cost
should stay flat: the work per run is linear in its samples (the cross-correlation is
O(samples x lags)). No assertion: numbers for people, not a timed test.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import synthetic_lane_change as slc  # noqa: E402

from vdspec.results import validate  # noqa: E402
from vdspec.spec import load_spec  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    print(f"{'runs':>5} {'best of ' + str(args.repeat):>12}  per run")
    for n in (6, 12, 24):
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            slc.write_runs(folder / "runs", n_runs=n)
            spec_path = slc.make_project(folder, runs_from=folder / "runs")
            best = float("inf")
            for _ in range(args.repeat):
                start = time.perf_counter()
                doc = validate(load_spec(spec_path))
                best = min(best, time.perf_counter() - start)
            m = doc["maneuvers"][0]
            assert m["error"] is None and len(m["runs"]) == n, (m["error"], len(m["runs"]))
            print(f"{n:>5} {best:>10.2f} s  {1000 * best / n:.0f} ms")


if __name__ == "__main__":
    main()
