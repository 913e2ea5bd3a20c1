"""Benchmark: the single-track FMU loaded once and reset per run vs loaded per run.

    .venv/bin/python benchmarks/bench_fmu.py [--runs 20] [--duration 10] [--dt 0.01] [--repeat 3]

Builds models/single_track into a temp folder, then times N step-steer runs (100 Hz data,
`duration` seconds each) three ways per interface:

  load once   FmuModel opened once, `simulate` N times (reset between runs) -- what vdspec does
  per run     FmuModel opened (read, extract, load library, instantiate) and closed for every run
  fmpy        plain `fmpy.simulate_fmu` per run (reads, extracts and instantiates every time)

Prints the best of `repeat` wall and CPU times. Findings: docs/models.md ("Performance").
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from vdspec.errors import Location  # noqa: E402
from vdspec.models.fmu import FmuModel  # noqa: E402
from vdspec.models.fmu_build import build_fmu  # noqa: E402
from vdspec.spec.model import ModelSpec, ModelVariable  # noqa: E402

LOC = Location("bench.yaml")


def spec(path: Path) -> ModelSpec:
    def mv(s, v):
        return ModelVariable(s, v, "", 1.0, LOC)

    return ModelSpec(
        kind="fmu", path=path, function=None, fmu_source=None,
        inputs=(mv("steering_wheel_angle", "swa"), mv("speed", "vx")),
        outputs=(mv("yaw_rate", "r"), mv("lateral_acceleration", "ay")),
        parameters={"steering_ratio": 16.0}, step_size=None, loc=LOC,
    )


def best(fn, repeat: int) -> tuple[float, float]:
    """Best wall time and best CPU time (process_time: less sensitive to other load) of repeat calls."""
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return min(wall), min(cpu)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--dt", type=float, default=0.01)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-me", action="store_true", help="co-simulation only (ME is ~40x slower)")
    args = ap.parse_args()

    import fmpy

    with tempfile.TemporaryDirectory() as tmp:
        fmu = build_fmu(ROOT / "models" / "single_track", Path(tmp) / "single_track.fmu")
        s = spec(fmu)
        t = np.round(np.arange(0.0, args.duration + args.dt / 2, args.dt), 12)
        swa = np.radians(40) * np.clip((t - 1.0) / 0.15, 0, 1)
        inputs = {"steering_wheel_angle": swa, "speed": np.full_like(t, 70 / 3.6)}
        structured = np.rec.fromarrays([t, swa, inputs["speed"]], names=["time", "swa", "vx"])

        print(f"{args.runs} runs of {args.duration:g} s at dt = {args.dt:g} s "
              f"({t.size} samples), best of {args.repeat}")
        print(f"{'interface':15s} {'mode':10s} {'wall s':>8s} {'ms/run':>8s} {'cpu ms/run':>11s}")
        interfaces = ["co-simulation"] if args.skip_me else ["co-simulation", "model-exchange"]
        for iface in interfaces:
            def once(iface=iface):
                with FmuModel(s, interface=iface) as m:
                    for _ in range(args.runs):
                        m.simulate(t, inputs)

            def per_run(iface=iface):
                for _ in range(args.runs):
                    with FmuModel(s, interface=iface) as m:
                        m.simulate(t, inputs)

            fmi_type = "CoSimulation" if iface == "co-simulation" else "ModelExchange"

            def plain_fmpy(fmi_type=fmi_type):
                for _ in range(args.runs):
                    fmpy.simulate_fmu(str(fmu), fmi_type=fmi_type, input=structured, output=["r", "ay"],
                                      start_values={"steering_ratio": 16.0}, output_interval=args.dt,
                                      stop_time=float(t[-1]))

            for mode, fn in (("load once", once), ("per run", per_run), ("fmpy", plain_fmpy)):
                wall, cpu = best(fn, args.repeat)
                print(f"{iface:15s} {mode:10s} {wall:8.3f} {1000 * wall / args.runs:8.2f} "
                      f"{1000 * cpu / args.runs:11.2f}")

        # what loading alone costs
        wall, cpu = best(lambda: FmuModel(s).close(), max(args.repeat, 5))
        print(f"open + close of the FMU alone: {1000 * wall:.2f} ms wall, {1000 * cpu:.2f} ms cpu")


if __name__ == "__main__":
    main()
