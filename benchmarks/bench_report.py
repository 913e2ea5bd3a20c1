"""Size and CPU time of the example's HTML report (issue 9, row "HTML report of the example").

    .venv/bin/python benchmarks/bench_report.py [--repeat 3]

The results document of requirements/compact_car.yaml is computed once (``validate``), then
``write_html`` writes the report into a temporary folder, twice each repeat: as shipped, with
every drawn series reduced to the plot's pixel resolution (``vdspec.report.svg.REDUCE``: the
min/max-per-column envelope, then the thinning), and with the reduction switched off (every
sample drawn). Figures:

- the report's size in kB (1000 bytes) against the size without the reduction; target <= 400 kB;
- the CPU time of writing it (`time.process_time`, min of repeats) against the same without the
  reduction: what the reduction costs (issue 9 sets no target for it).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "requirements" / "compact_car.yaml"
TARGET_KB = 400.0


def _write(doc: dict, path: Path, reduce: bool) -> tuple[float, int]:
    """CPU seconds of ``write_html`` with the reduction on or off, and the bytes written."""
    from vdspec.report import svg, write_html

    before = svg.REDUCE
    svg.REDUCE = reduce
    try:
        start = time.process_time()
        write_html(doc, path)
        cpu = time.process_time() - start
    finally:
        svg.REDUCE = before
    return cpu, path.stat().st_size


def measure(repeat: int = 3) -> list[dict]:
    """The report figures (module doc)."""
    from vdspec.results import validate
    from vdspec.spec import load_spec

    doc = validate(load_spec(SPEC))
    cpu: dict[bool, list[float]] = {True: [], False: []}
    size: dict[bool, int] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for reduce in (True, False):
            _write(doc, Path(tmp) / "warm-up.html", reduce)
        for _ in range(repeat):
            for reduce in (True, False):
                seconds, size[reduce] = _write(doc, Path(tmp) / f"report-{reduce}.html", reduce)
                cpu[reduce].append(seconds)
    kb, kb_off = size[True] / 1000.0, size[False] / 1000.0
    return [
        {"figure": "HTML report of the example (size)", "value": kb, "unit": "kB",
         "anchor": "the same report with the pixel-resolution reduction off (every sample drawn)",
         "anchor_value": kb_off, "ratio": kb / kb_off, "target": f"<= {TARGET_KB:.0f} kB", "ok": kb <= TARGET_KB},
        {"figure": "HTML report of the example (CPU time of write_html)", "value": min(cpu[True]), "unit": "s",
         "anchor": "the same with the pixel-resolution reduction off", "anchor_value": min(cpu[False]),
         "ratio": min(cpu[True]) / min(cpu[False]), "target": "none (informational)", "ok": True,
         "min": min(cpu[True]), "median": statistics.median(cpu[True])},
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    for f in measure(args.repeat):
        spread = f" (min {f['min']:.3f}, median {f['median']:.3f})" if "min" in f else ""
        print(f"{f['figure']}: {f['value']:.3f} {f['unit']}{spread}; anchor {f['anchor_value']:.3f} {f['unit']} "
              f"({f['anchor']}); ratio {f['ratio']:.3f}; target {f['target']} {'ok' if f['ok'] else 'NOT MET'}")


if __name__ == "__main__":
    main()
