"""Benchmark: the CPU cost of ``import vdspec.cli`` and of ``vdspec check`` (issue 9).

    .venv/bin/python benchmarks/bench_import_check.py [--repeat 5] [--top 15] [--no-bytecode-cache]

Each figure is the CPU time (user + sys) of a fresh child interpreter, the minimum of
``--repeat`` runs, taken from ``resource.getrusage(RUSAGE_CHILDREN)`` before and after:

(a) ``python -c "import numpy, fmpy"``: the anchor, what any FMU-driving tool loads;
(b) ``python -c "import vdspec.cli"``;
(c) ``python -m vdspec.cli check requirements/compact_car.yaml``;

and prints the ratios (b)/(a) and (c)/(a) (target of issue 9: (c)/(a) <= 1.5). Then
(d) ``python -X importtime`` of (c): the heavy packages that were loaded (``sys.modules``), with
the import time summed over their modules, and the slowest imports started at the top level (the
script or a function-level import) with their cumulative time.

The children compile to a bytecode cache in a temporary folder (``PYTHONPYCACHEPREFIX``, one
warm-up run of each command first), as an installed package runs; ``--no-bytecode-cache``
keeps the environment as it is (with ``PYTHONDONTWRITEBYTECODE`` every vdspec module is
compiled in every run). No assertion: numbers for people, not a timed test.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPEC = "requirements/compact_car.yaml"

COMMANDS = {
    "a": ("import numpy, fmpy", ["-c", "import numpy, fmpy"]),
    "b": ("import vdspec.cli", ["-c", "import vdspec.cli"]),
    "c": (f"vdspec check {SPEC}", ["-m", "vdspec.cli", "check", SPEC]),
}
HEAVY = ("numpy", "fmpy", "yaml", "lxml", "scipy", "scipy.special", "scipy.stats", "scipy.signal",
         "scipy.io", "pandas", "jinja2", "asammdf", "pyarrow")


def _child_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def cpu_seconds(args: list[str], env: dict[str, str]) -> float:
    """CPU time (user + sys) of one child interpreter running ``args``."""
    before = _child_cpu()
    done = subprocess.run([sys.executable, *args], cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, text=True)
    cpu = _child_cpu() - before
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed ({done.returncode}):\n{done.stderr}")
    return cpu


_IMPORTTIME = re.compile(r"^import time:\s+(\d+) \|\s+(\d+) \|( *)(\S+)\s*$")


def import_times(args: list[str], env: dict[str, str]) -> list[tuple[str, int, float, float]]:
    """(module, nesting depth, self seconds, cumulative seconds) of every module ``args``
    imported (``python -X importtime``)."""
    done = subprocess.run([sys.executable, "-X", "importtime", *args], cwd=ROOT, env=env,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    rows = []
    for line in done.stderr.splitlines():
        m = _IMPORTTIME.match(line)
        if m:
            rows.append((m.group(4), (len(m.group(3)) - 1) // 2, int(m.group(1)) * 1e-6,
                         int(m.group(2)) * 1e-6))
    return rows


_LOADED = """import runpy, sys
sys.argv = ["vdspec"] + sys.argv[1:]
try:
    runpy.run_module("vdspec.cli", run_name="__main__", alter_sys=True)
except SystemExit:
    pass
print(" ".join(sorted(sys.modules)), file=sys.stderr)
"""


def loaded_modules(args: list[str], env: dict[str, str]) -> set[str]:
    """``sys.modules`` after running the vdspec command line with ``args``."""
    done = subprocess.run([sys.executable, "-c", _LOADED, *args], cwd=ROOT, env=env,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    return set(done.stderr.splitlines()[-1].split())


def _environment(bytecode_cache: bool) -> tuple[dict[str, str], str | None]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    cache = None
    if bytecode_cache:
        cache = tempfile.mkdtemp(prefix="vdspec-pyc-")
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = cache
    return env, cache


def timings(repeat: int, env: dict[str, str]) -> dict[str, list[float]]:
    """Sorted CPU seconds of every command of `COMMANDS`, after one warm-up run of each."""
    for _, cmd in COMMANDS.values():  # warm-up: the bytecode cache, the OS file cache
        cpu_seconds(cmd, env)
    return {key: sorted(cpu_seconds(cmd, env) for _ in range(repeat)) for key, (_, cmd) in COMMANDS.items()}


def measure(repeat: int = 3) -> list[dict]:
    """The figures (b)/(a) and (c)/(a) for ``benchmarks/run.py``."""
    env, cache = _environment(True)
    try:
        times = timings(repeat, env)
    finally:
        if cache is not None:
            shutil.rmtree(cache, ignore_errors=True)
    a = times["a"]
    figures = []
    for key, target in (("b", None), ("c", 1.5)):
        v = times[key]
        ratio = v[0] / a[0]
        figures.append({
            "figure": f"{COMMANDS[key][0]}, CPU / import numpy, fmpy", "value": v[0], "unit": "s",
            "min": v[0], "median": v[len(v) // 2], "anchor": COMMANDS["a"][0], "anchor_value": a[0],
            "anchor_median": a[len(a) // 2], "ratio": ratio,
            "target": "(context)" if target is None else f"<= {target}x",
            "ok": True if target is None else ratio <= target,
        })
    return figures


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--top", type=int, default=15, help="top-level imports listed in (d)")
    ap.add_argument("--no-bytecode-cache", action="store_true",
                    help="do not add a bytecode cache (keep PYTHONDONTWRITEBYTECODE if set)")
    args = ap.parse_args()
    env, cache = _environment(not args.no_bytecode_cache)
    try:
        measured = timings(args.repeat, env)
        best = {}
        for key, (label, _) in COMMANDS.items():
            times = measured[key]
            best[key] = times[0]
            print(f"({key}) {label:<44} CPU min {times[0]:6.3f} s  median {times[len(times) // 2]:6.3f} s")
        print(f"bytecode cache: {'off (environment as is)' if cache is None else 'on'}; "
              f"min of {args.repeat} runs each")
        print(f"ratio (b)/(a) import vdspec.cli / import numpy, fmpy: {best['b'] / best['a']:5.2f}")
        print(f"ratio (c)/(a) vdspec check      / import numpy, fmpy: {best['c'] / best['a']:5.2f}"
              "  (target <= 1.5)")

        rows = import_times(COMMANDS["c"][1], env)
        loaded = loaded_modules(COMMANDS["c"][1][2:], env)
        print(f"\n(d) python -X importtime, {COMMANDS['c'][0]}: {len(loaded)} modules loaded")
        print("  heavy packages (import time summed over their modules; - = not loaded):")
        cells = []
        for h in HEAVY:
            own = sum(r[2] for r in rows if r[0] == h or r[0].startswith(h + "."))
            cells.append(f"{h} {own * 1e3:.0f} ms" if h in loaded else f"{h} -")
        for k in range(0, len(cells), 7):
            print("    " + ", ".join(cells[k:k + 7]))
        top = sorted((r for r in rows if r[1] == 0), key=lambda r: -r[3])[: args.top]
        print(f"  top-level imports by cumulative time (top {len(top)}):")
        for name, _, _, cum in top:
            print(f"    {cum * 1e3:8.1f} ms  {name}")
    finally:
        if cache is not None:
            shutil.rmtree(cache, ignore_errors=True)


if __name__ == "__main__":
    main()
