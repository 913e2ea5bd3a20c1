"""Benchmark: checking large requirements documents (issue 12, item 10: linear in the size).

    .venv/bin/python benchmarks/bench_spec_loader.py [--requirements 20000] [--megabytes 50]

Builds, from the bundled ``requirements/compact_car.yaml``, documents that differ only in size:

* node-heavy: ``--requirements`` extra requirements (10 YAML nodes each) and ten times as many,
  so the ratio of the two check times is the growth with size (10 for linear work);
* text-heavy: ``--megabytes`` of comment lines, and of one block-scalar description.

Baselines measured in the same run: ``check_spec`` of the bundled document (the fixed cost:
imports, the model and the run files) and ``yaml.load`` with PyYAML's libyaml loader
(``CSafeLoader``) of the same node-heavy text, i.e. the fastest way PyYAML has to read it
without locations. Prints seconds (best of ``--repeat``) and the ratios.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from vdspec.spec.loader import check_spec  # noqa: E402

BASE = (ROOT / "requirements" / "compact_car.yaml").read_text(encoding="utf-8")


def node_heavy(n: int) -> str:
    rows = "".join(f"  - {{id: REQ-X{i}, title: Requirement {i} of a large document, derived_from: [RE-1], "
                   "waived: generated for the size benchmark}\n" for i in range(n))
    return BASE.replace("requirements:\n", "requirements:\n" + rows, 1)


def comments(megabytes: float) -> str:
    line = "# " + "a long comment line of a requirements document, " * 2 + "\n"
    return BASE.replace("options:\n", line * int(megabytes * 1e6 / len(line)) + "options:\n", 1)


def description(megabytes: float) -> str:
    line = "      " + "the requirement text goes on about the vehicle and the road, " * 2 + "\n"
    head = ("  - id: REQ-LONG\n    title: long\n    derived_from: [RE-1]\n    waived: size benchmark\n"
            "    text: |\n")
    return BASE.replace("requirements:\n", "requirements:\n" + head + line * int(megabytes * 1e6 / len(line)), 1)


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--requirements", type=int, default=20000)
    ap.add_argument("--megabytes", type=float, default=50.0)
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="vdspec-bench-"))
    try:
        # the document's relative paths (model, runs) must resolve: work beside the bundled one
        shutil.copytree(ROOT / "requirements", folder / "requirements")
        for name in ("data", "models"):
            (folder / name).symlink_to(ROOT / name)
        bundled = folder / "requirements" / "compact_car.yaml"
        check_spec(bundled)  # imports and first-use caches out of the way
        fixed = best(lambda: check_spec(bundled), args.repeat)
        print(f"bundled document ({len(BASE) / 1e6:.2f} MB): {fixed:.2f} s (the fixed cost)")

        rows = []
        for n in (args.requirements, 10 * args.requirements):
            text = node_heavy(n)
            path = folder / "requirements" / f"nodes_{n}.yaml"
            path.write_text(text, encoding="utf-8")
            problems = check_spec(path)
            assert not problems, problems[:3]
            checked = best(lambda path=path: check_spec(path), 1 if n > args.requirements else args.repeat)
            pyyaml = best(lambda text=text: yaml.load(text, Loader=yaml.CSafeLoader), 1)
            rows.append((n, len(text) / 1e6, checked - fixed, pyyaml))
            print(f"{n:>7} requirements ({len(text) / 1e6:6.1f} MB): check_spec {checked:6.2f} s, "
                  f"above the fixed cost {checked - fixed:6.2f} s; yaml.load(CSafeLoader) {pyyaml:6.2f} s; "
                  f"ratio {(checked - fixed) / pyyaml:.2f}")
        (n1, mb1, t1, _), (n2, mb2, t2, _) = rows
        print(f"growth: {mb2 / mb1:.1f}x the size -> {t2 / t1:.1f}x the time (linear: {mb2 / mb1:.1f}x)")

        for name, text in (("comment lines", comments(args.megabytes)),
                           ("one description", description(args.megabytes))):
            path = folder / "requirements" / "text.yaml"
            path.write_text(text, encoding="utf-8")
            problems = check_spec(path)
            assert not problems, problems[:3]
            checked = best(lambda path=path: check_spec(path), 1)
            print(f"{args.megabytes:g} MB of {name}: check_spec {checked:.2f} s "
                  f"({checked / fixed:.1f}x the bundled document)")
    finally:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
