"""Benchmark: the executors on a campaign of FMU runs (docs/execution.md, "Measured").

    .venv/bin/python benchmarks/bench_executor.py [--runs 200] [--duration 30] [--workers 2]

Generates `runs` synthetic step-steer runs of `duration` s at 100 Hz (benchmarks/campaign.py) that
drive the bundled single-track FMU, then measures in one process, on this machine:

1. the simulation phase (`Simulator.simulate_runs` of `runs` runs, after 4 more started the
   workers and loaded the model in each) with the serial executor, the processes executor, the
   dask executor joined to a LocalCluster started beforehand (its start is timed on its own),
   and the cache cold / warm (best of --repeat, the cold cache once);
   every executor's outputs are compared bit for bit;
2. the whole `vdspec run` (a subprocess: import, checks, reading, simulation, analysis, report)
   with each executor, wall time, and the results JSON of the three compared byte for byte.

Prints the times and the ratios against the serial executor measured in the same run. No
assertion: numbers for people, never a timed test.
"""

from __future__ import annotations

import argparse
import logging
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).parent))

from campaign import make_campaign  # noqa: E402

from vdspec.data import load_runs  # noqa: E402
from vdspec.execution import ExecutionSettings, Simulator  # noqa: E402
from vdspec.spec import load_spec  # noqa: E402

REPEAT = 3


WARM = 4  # runs simulated before the timing: the workers started and the model loaded


def simulation_phase(spec, runs, repeat: int | None = None, **settings) -> tuple[float, list]:
    """Best wall time of ``repeat`` fresh simulators for ``runs[WARM:]``, after ``runs[:WARM]``
    started the workers and loaded the model in each (in a real run that happens while the
    files are read). This machine's timing noise is large: best of ``repeat``."""
    best, outputs = float("inf"), None
    for _ in range(repeat or REPEAT):
        with Simulator(spec, ExecutionSettings.resolve(spec, **settings)) as simulator:
            simulator.simulate_runs(runs[:WARM])
            start = time.perf_counter()
            outputs = simulator.simulate_runs(runs[WARM:])
            best = min(best, time.perf_counter() - start)
    return best, outputs


def end_to_end(spec_path: Path, out: Path, *options: str) -> float:
    best = float("inf")
    for _ in range(REPEAT):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "vdspec.cli", "run", str(spec_path), "--json", str(out),
                        "--html", str(out.with_suffix(".html")), "--no-cache", *options],
                       check=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3, help="best of N for every timing")
    args = ap.parse_args()
    global REPEAT
    REPEAT = args.repeat
    workers = str(args.workers)

    with tempfile.TemporaryDirectory(prefix="vdspec-bench-") as tmp:
        tmp = Path(tmp)
        spec_path = make_campaign(tmp, args.runs + WARM, args.duration)
        spec = load_spec(spec_path)
        runs = load_runs(spec.maneuvers[0], 0.01)
        print(f"{args.runs} runs (+{WARM} that start the workers) x {args.duration:g} s at 100 Hz "
              f"through the single-track FMU; {args.workers} workers on {os.cpu_count()} cores")

        serial, reference = simulation_phase(spec, runs, executor="serial", cache=False)
        processes, out_p = simulation_phase(spec, runs, executor="processes", workers=args.workers, cache=False)

        from distributed import LocalCluster

        start = time.perf_counter()
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        cluster_start = time.perf_counter() - start
        try:
            dask, out_d = simulation_phase(spec, runs, executor=f"dask={cluster.scheduler_address}", cache=False)
        finally:
            cluster.close()
        cache = tmp / "cache"
        cold, out_c = simulation_phase(spec, runs, 1, executor="processes", workers=args.workers, cache_dir=cache)
        warm, out_w = simulation_phase(spec, runs, executor="processes", workers=args.workers, cache_dir=cache)
        same = all(all(np.array_equal(a[k], b[k]) for k in a)
                   for outs in (out_p, out_d, out_c, out_w) for a, b in zip(reference, outs, strict=True))

        print("\nsimulation phase (Simulator.simulate_runs, workers started)  wall s   speed-up vs serial")
        print(f"  serial                                          {serial:8.2f}   1.00x")
        print(f"  processes, {workers} workers                           {processes:8.2f}   {serial / processes:.2f}x")
        print(f"  dask, LocalCluster of {workers} workers (started apart)  {dask:8.2f}   {serial / dask:.2f}x"
              f"   (cluster start {cluster_start:.2f} s)")
        print(f"  processes, cache cold                           {cold:8.2f}   {serial / cold:.2f}x")
        print(f"  processes, cache warm                           {warm:8.2f}   {warm / cold:.1%} of the cold run")
        print(f"  outputs bit-identical across executors and cache: {'yes' if same else 'NO'}")

        times, texts = {}, {}
        for name, options in (("serial", ("--executor", "serial")),
                              ("processes", ("--executor", "processes", "--workers", workers)),
                              ("dask", ("--executor", "dask", "--workers", workers))):
            out = tmp / f"{name}.json"
            times[name] = end_to_end(spec_path, out, *options)
            texts[name] = out.read_bytes() if out.exists() else b""
        identical = texts["serial"] == texts["processes"] == texts["dask"] != b""
        print("\nwhole `vdspec run` (import, checks, reading, simulation, analysis, report)   wall s")
        for name, value in times.items():
            ratio = times["serial"] / value
            print(f"  {name:<10} {value:8.2f}   {ratio:.2f}x" + ("  (includes starting the LocalCluster)"
                                                                  if name == "dask" else ""))
        print(f"  results JSON identical (serial, processes, dask): {'yes' if identical else 'NO'}")


if __name__ == "__main__":
    main()
