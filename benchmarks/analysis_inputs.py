"""What the analysis benchmarks share (bench_step_analysis, bench_spectral, bench_lane_change):
one maneuver of the example with its files read and its runs simulated once, a stand-in for the
`Simulator` that hands those simulations back, and CPU seconds per repeat."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "requirements" / "compact_car.yaml"


class Precomputed:
    """Stands in for the `Simulator`: the outputs simulated beforehand, by the run's id."""

    def __init__(self, runs: Iterable, sims: Iterable[dict]):
        self.sims = {id(r): s for r, s in zip(runs, sims, strict=True)}

    def submit_run(self, run):
        return None

    def simulate_runs(self, runs):
        return [self.sims[id(r)] for r in runs]


def example_inputs(maneuver_id: str):
    """(spec, maneuver, runs, simulations) of one maneuver of the example: its files read and its
    runs simulated once, serially and without the cache."""
    from vdspec.execution import ExecutionSettings, Simulator
    from vdspec.maneuvers import load_analysed_runs
    from vdspec.spec import load_spec

    spec = load_spec(SPEC)
    maneuver = next(m for m in spec.maneuvers if m.id == maneuver_id)
    runs = load_analysed_runs(maneuver, float(maneuver.analysis["sample_time"]))
    with Simulator(spec, ExecutionSettings.resolve(spec, executor="serial", cache=False)) as simulator:
        sims = simulator.simulate_runs(runs)
    return spec, maneuver, runs, sims


def cpu_times(fn: Callable[[], object], repeat: int) -> list[float]:
    """CPU seconds (``time.process_time``) of ``fn()``, once per repeat."""
    out = []
    for _ in range(repeat):
        start = time.process_time()
        fn()
        out.append(time.process_time() - start)
    return out
