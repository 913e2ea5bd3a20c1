"""Wall time of the bundled example validation, and how it scales with the number of runs.

    .venv/bin/python benchmarks/bench_example.py [--repeat 3]

Prints the time of `validate()` on requirements/compact_car.yaml (12 runs: read, simulate
through the FMU, analyse 34 checks) and on copies of the spec whose runs glob matches the same
files 2x and 4x (via a temporary folder of symlinks), to show the cost is linear in the runs.
No assertion: numbers for people, not a timed test.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

from vdspec.results import validate
from vdspec.spec import load_spec

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "requirements" / "compact_car.yaml"


def _timed(spec_path: Path, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        validate(load_spec(spec_path))
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    validate(load_spec(SPEC))  # builds the FMU once if needed
    runs = sorted((ROOT / "data" / "step_70kph").glob("run*.csv"))
    print(f"{'runs':>5} {'best of ' + str(args.repeat):>12}  per run")
    for factor in (1, 2, 4):
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            (tmp / "requirements").mkdir()
            data = tmp / "data" / "step_70kph"
            data.mkdir(parents=True)
            for k in range(factor):
                for r in runs:
                    (data / f"{r.stem}_{k}.csv").symlink_to(r)
            for name in ("models", "build"):
                (tmp / name).symlink_to(ROOT / name)
            spec = tmp / "requirements" / SPEC.name
            shutil.copy(SPEC, spec)
            n = factor * len(runs)
            seconds = _timed(spec, args.repeat)
            print(f"{n:>5} {seconds:>10.2f} s  {1000 * seconds / n:.0f} ms")


if __name__ == "__main__":
    main()
