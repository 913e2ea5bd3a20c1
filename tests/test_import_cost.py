"""Import cost, structurally (issue 9): the modules ``vdspec check`` and ``load_spec`` import
do not load scipy.stats, scipy.signal or pandas; those load where they are used (the
Student-t quantile from scipy.special, the CSV reader, the filters and the spectra).
The time itself is measured by benchmarks/bench_import_check.py, not here."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

LAZY = ("scipy.stats", "scipy.signal", "pandas")

STATEMENTS = {
    "cli": "import vdspec.cli",
    "spec": "import vdspec.spec",
    "core": "import vdspec.stats, vdspec.criteria, vdspec.data, vdspec.metrics.frequency, vdspec.maneuvers",
    "signals": "import vdspec.signals.correlation, vdspec.signals.extrema, vdspec.signals.filters, "
               "vdspec.signals.spectral",
    # what load_spec imports for a document of every type: each plug-in's metric registry
    "metric registries": "from vdspec.plugins import registered\n"
                         "for plugin in registered().values():\n    plugin.metrics()",
}


def loaded_after(statement: str) -> set[str]:
    code = f"import sys\n{statement}\nprint(' '.join(sys.modules))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(done.stdout.split())


@pytest.mark.parametrize("name", STATEMENTS)
def test_heavy_modules_load_where_used(name):
    loaded = loaded_after(STATEMENTS[name]) & set(LAZY)
    assert not loaded, f"{STATEMENTS[name]!r} imports {sorted(loaded)}"


def test_t_quantile_is_scipy_stats_t_ppf():
    from scipy import stats

    from vdspec.stats import t_quantile

    for df in (1, 2, 3, 5, 11, 29, 30, 100, 1000):
        for p in (0.0, 0.05, 0.5, 0.9, 0.95, 0.975, 0.995, 1.0):
            q, expected = t_quantile(p, df), stats.t.ppf(p, df)
            assert q == expected and math.copysign(1, q) == math.copysign(1, expected)
            assert type(q) is type(expected)
