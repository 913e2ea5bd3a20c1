"""``project.min_runs`` (issue 12, item 4): the least number of runs behind a check's interval.

`vdspec check` refuses a maneuver with fewer run files; at run time a check whose interval comes
from fewer runs (runs left out, a metric undefined in some) is ERROR, not evaluated, whatever
its verdict would have been."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import synthetic  # noqa: E402

from vdspec import criteria as crit  # noqa: E402
from vdspec.cli import main  # noqa: E402
from vdspec.spec.loader import check_spec, load_spec  # noqa: E402


def _check(n, verdict="PASS"):
    return {"verdict": verdict, "message": "", "experiment": {"n": n}, "bounds": {"lower": 0.0, "upper": 1.0},
            "simulation": {"value": 0.5 if verdict == "PASS" else 1.5}, "warnings": []}


@pytest.mark.parametrize("verdict", ["PASS", "FAIL"])
def test_fewer_runs_than_demanded_is_not_evaluated(verdict):
    check = crit.annotate(_check(3, verdict), 0.95, min_runs=4)
    assert check["verdict"] == crit.ERROR
    assert check["message"] == (f"not evaluated: the interval comes from 3 runs, and project.min_runs demands at "
                                f"least 4 (it would have been {verdict}); add runs, or lower project.min_runs")
    assert check["warnings"] == []  # an ERROR gets none of the core's warnings
    assert check["margin"]["value"] == pytest.approx(0.5 if verdict == "PASS" else -0.5)  # numbers kept


def test_enough_runs_keep_their_verdict_and_the_default_is_two():
    assert crit.annotate(_check(4), 0.95, min_runs=4)["verdict"] == crit.PASS
    assert crit.annotate(_check(2), 0.95)["verdict"] == crit.PASS  # default: 2, a few-runs warning only
    assert [w["code"] for w in crit.annotate(_check(2), 0.95)["warnings"]] == ["few-runs"]
    # a metric of the averaged signal has no n: not counted (its runs are the maneuver's)
    moa = {**_check(None), "experiment": {"n": None, "value": 0.5}}
    assert crit.annotate(moa, 0.95, min_runs=10)["verdict"] == crit.PASS
    assert crit.annotate(_check(1, "ERROR"), 0.95, min_runs=3)["message"] == ""  # an ERROR stays as it was


def _project(tmp_path: Path, line: str, n_runs: int = 5) -> Path:
    spec = synthetic.make_project(tmp_path, n_runs=n_runs)
    text = spec.read_text().replace("  confidence: 0.95\n", f"  confidence: 0.95\n  {line}\n", 1)
    spec.write_text(text)
    return spec


def test_the_loader_reads_min_runs(tmp_path):
    spec = load_spec(_project(tmp_path, "min_runs: 4"))
    assert spec.project.min_runs == 4
    assert load_spec(synthetic.make_project(tmp_path / "default")).project.min_runs == 2


@pytest.mark.parametrize("value, shown", [("1", "1"), ("2.5", "2.5"), ("true", "the boolean true"),
                                          ("three", "'three'"), ("[3]", "a list")])
def test_a_bad_min_runs_is_a_located_error(tmp_path, value, shown):
    spec = _project(tmp_path, f"min_runs: {value}")
    problems = [p for p in check_spec(spec) if "min_runs" in p.message]
    assert len(problems) == 1, problems
    p = problems[0]
    assert p.message.startswith("project.min_runs: expected a whole number of runs >= 2, got ")
    assert shown in p.message
    assert p.location.line == 6 and "min_runs: 3" in p.hint


def test_check_refuses_a_maneuver_with_fewer_run_files(tmp_path):
    spec = _project(tmp_path, "min_runs: 6", n_runs=5)
    problems = [p for p in check_spec(spec) if "matched" in p.message]
    assert [p.message for p in problems] == [
        "maneuvers[0].runs: 'runs/run*.csv' matched 5 runs; project.min_runs demands at least 6 repeated runs"]
    assert problems[0].hint.endswith("; or lower project.min_runs")
    assert not [p for p in check_spec(_project(tmp_path / "ok", "min_runs: 5")) if "matched" in p.message]


def test_run_records_min_runs_and_errs_checks_below_it(tmp_path, capsys):
    # 5 run files and min_runs 5: every check rests on all 5 runs and keeps its verdict
    spec = _project(tmp_path, "min_runs: 5")
    out = tmp_path / "r.json"
    status = main(["run", str(spec), "--json", str(out), "--html", str(tmp_path / "r.html"),
                   "--executor", "serial", "--no-cache"])
    doc = json.loads(out.read_text())
    assert doc["project"]["min_runs"] == 5
    assert status in (0, 4) and doc["summary"]["errors"] == 0
    checks = [c for m in doc["maneuvers"] for c in m["checks"]]
    counts = [c["experiment"]["n"] for c in checks if c["comparison"] == "average_of_metrics"]
    assert counts and all(n == 5 for n in counts)
    # the same results annotated with min_runs 6: every average_of_metrics and edz check ERRORs
    for check in checks:
        n = (check.get("experiment") or {}).get("n")
        before = check["verdict"]
        crit.annotate(check, 0.95, min_runs=6)
        if isinstance(n, int) and before in ("PASS", "FAIL"):
            assert check["verdict"] == "ERROR" and "demands at least 6" in check["message"]
    assert np.isfinite(doc["project"]["confidence"])
