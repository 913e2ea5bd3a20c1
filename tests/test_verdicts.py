"""Verdicts that can be trusted (issue 12): margins, borderline and few-run warnings, the
floating-point tolerance of the bounds, exit statuses, the reasons `vdspec run` prints, and
results that do not depend on the working directory."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

sys.path.insert(0, str(Path(__file__).parent))
import synthetic  # noqa: E402

from vdspec import criteria as crit  # noqa: E402
from vdspec.cli import main, run_status  # noqa: E402
from vdspec.spec.model import Allowance  # noqa: E402

TENTH = Allowance("absolute", 0.1, "0.1")


# -- the tolerance of the bounds --------------------------------------------------------------


def test_a_verdict_does_not_hang_on_rounding():
    """The seed's table row: 1.66 - 0.1 evaluates to 1.5599999999999998; 1.56 is on the bound."""
    assert 1.66 - 0.1 != 1.56
    c = crit.metrics_of_average(1.66, 1.56, TENTH, "peak_value")
    assert c.verdict == crit.PASS and c.message == ""
    # and the same value a little further out, beyond rounding, fails
    assert crit.metrics_of_average(1.66, 1.56 - 1e-6, TENTH, "peak_value").verdict == crit.FAIL


@given(st.floats(-1e6, 1e6), st.floats(1e-6, 1e3), st.floats(0.0, 1.0))
def test_inside_is_the_closed_interval_up_to_the_tolerance(lower, width, where):
    upper = lower + width
    value = lower + where * width
    assert crit.inside(value, lower, upper)
    scale = max(abs(lower), abs(upper))
    assert not crit.inside(upper + 1e-6 * scale + 1e-6, lower, upper)
    assert not crit.inside(lower - 1e-6 * scale - 1e-6, lower, upper)


# -- margins ----------------------------------------------------------------------------------


def test_margin_is_the_signed_distance_to_the_nearest_bound():
    assert crit.margin(1.2, 1.0, 2.0) == pytest.approx({"value": 0.2, "share": 0.2, "borderline": False})
    m = crit.margin(2.1, 1.0, 2.0)  # outside, above
    assert m["value"] == pytest.approx(-0.1) and m["share"] == pytest.approx(-0.1)
    assert not m["borderline"]
    assert crit.margin(1.96, 1.0, 2.0)["borderline"]
    assert crit.margin(0.98, 1.0, 2.0)["borderline"]  # just outside: a borderline FAIL
    assert crit.margin(1.0, 1.0, 1.0)["share"] is None and crit.margin(1.0, 1.0, 1.0)["borderline"]
    assert crit.margin(None, 1.0, 2.0) is None and crit.margin(float("nan"), 1.0, 2.0) is None


@given(st.floats(-100, 100), st.floats(0.01, 10), st.floats(-0.5, 1.5), st.floats(-50, 50))
def test_margin_is_invariant_to_a_shift(lower, width, where, shift):
    value = lower + where * width
    a = crit.margin(value, lower, lower + width)
    b = crit.margin(value + shift, lower + shift, lower + width + shift)
    assert b["value"] == pytest.approx(a["value"], abs=1e-9)
    assert b["share"] == pytest.approx(a["share"], abs=1e-8)


def test_every_check_carries_its_margin_and_a_borderline_warning():
    exp = [1.0, 1.1, 0.9, 1.05, 0.95]
    ci = stats.t.interval(0.95, 4, loc=np.mean(exp), scale=stats.sem(exp))
    near = ci[1] - 0.01 * (ci[1] - ci[0])  # 1 % of the width inside the upper bound
    check = crit.average_of_metrics(exp, [near] * 5, None, "peak_value", 0.95).as_dict()
    crit.annotate(check, 0.95)
    assert check["verdict"] == crit.PASS
    assert check["margin"]["value"] == pytest.approx(0.01 * (ci[1] - ci[0]), rel=1e-6)
    assert check["margin"]["share"] == pytest.approx(0.01, rel=1e-6)
    assert [w["code"] for w in check["warnings"]] == ["borderline"]
    assert "1 % of the accepted width inside" in check["warnings"][0]["message"]
    mid = crit.average_of_metrics(exp, [1.0] * 5, None, "peak_value", 0.95).as_dict()
    assert crit.annotate(mid, 0.95)["warnings"] == []


def test_the_edz_margin_is_at_the_closest_judged_sample():
    t = np.linspace(0.0, 1.0, 11)
    runs = np.vstack([np.sin(t) + d for d in (-0.1, 0.0, 0.1)])
    mean, lower, upper = (np.asarray(a) for a in __import__("vdspec.stats", fromlist=["edz"]).edz(runs, 0.95))
    sim = mean.copy()
    sim[4] = upper[4] - 0.02 * (upper[4] - lower[4])
    part, _ = crit.edz_check(t, runs, sim, None, None, 0.95)
    m = part["edz"]["margin"]
    assert part["verdict"] == crit.PASS
    assert m["value"] == pytest.approx(0.02 * (upper[4] - lower[4]))
    assert m["share"] == pytest.approx(0.02) and m["borderline"]
    sim[4] = upper[4] + 0.5
    part, _ = crit.edz_check(t, runs, sim, None, None, 0.95)
    assert part["verdict"] == crit.FAIL and part["edz"]["margin"]["value"] == pytest.approx(-0.5)
    # an excluded sample is not the closest one
    part, _ = crit.edz_check(t, runs, sim, None, (0.35, 0.45), 0.95)
    assert part["verdict"] == crit.PASS and part["edz"]["margin"]["value"] > 0


# -- few runs ---------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [2, 3, 4, 5, 10, 30])
@pytest.mark.parametrize("confidence", [0.9, 0.95, 0.99])
def test_the_widening_factor_is_the_t_over_the_normal_quantile(n, confidence):
    p = 0.5 * (1 + confidence)
    assert crit.t_widening(n, confidence) == pytest.approx(stats.t.ppf(p, n - 1) / stats.norm.ppf(p), rel=1e-10)


@pytest.mark.parametrize("n, warned", [(2, True), (3, True), (4, False), (8, False)])
def test_few_runs_are_a_warning_with_n_and_the_factor(n, warned):
    rng = np.random.default_rng(n)
    exp = 1.0 + 0.05 * rng.standard_normal(n)
    check = crit.annotate(crit.average_of_metrics(exp, [float(np.mean(exp))] * n, None, "gain", 0.95).as_dict(),
                          0.95)
    few = [w for w in check["warnings"] if w["code"] == "few-runs"]
    assert bool(few) == warned
    if warned:
        factor = stats.t.ppf(0.975, n - 1) / stats.norm.ppf(0.975)
        assert f"{n} runs" in few[0]["message"] and f"{factor:.2g} times" in few[0]["message"]


def test_annotate_keeps_a_plugins_warnings_and_adds_none_to_an_error():
    check = {"verdict": "PASS", "experiment": {"n": 2}, "bounds": {"lower": 0.0, "upper": 1.0},
             "simulation": {"value": 0.5}, "warnings": [{"code": "partial-coverage", "message": "m"}]}
    crit.annotate(check, 0.95)
    assert [w["code"] for w in check["warnings"]] == ["partial-coverage", "few-runs"]
    crit.annotate(check, 0.95)  # idempotent
    assert [w["code"] for w in check["warnings"]] == ["partial-coverage", "few-runs"]
    error = crit.annotate(crit.error_comparison("no value").as_dict(), 0.95)
    assert error["warnings"] == [] and error["margin"] is None
    assert set(crit.WARNING_CODES) >= {"few-runs", "borderline", "partial-coverage", "unsettled"}


# -- exit statuses, printed reasons -----------------------------------------------------------


def _doc(errors=0, failed=0, warned=0):
    return {"summary": {"errors": errors, "failed": failed, "with_warnings": warned}}


def test_exit_status_precedence():
    assert run_status(_doc(), spec_errors=True) == 2
    assert run_status(_doc(errors=1, failed=3, warned=2)) == 3
    assert run_status(_doc(failed=3, warned=2)) == 1
    assert run_status(_doc(warned=2)) == 4
    assert run_status(_doc()) == 0


def test_run_prints_each_errors_reason_under_its_requirement_and_exits_3(tmp_path, capsys):
    spec = synthetic.make_project(tmp_path)
    (tmp_path / "model.py").write_text("def simulate(t, inputs, params):\n    raise ValueError('tyre map missing')\n")
    status = main(["run", str(spec), "--json", str(tmp_path / "r.json"), "--html", str(tmp_path / "r.html"),
                   "--executor", "serial", "--no-cache"])
    out = capsys.readouterr().out
    assert status == 3
    lines = out.splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("ERROR"))
    assert lines[first + 1].startswith("    ERROR ") and "tyre map missing" in lines[first + 1]


def test_few_runs_exit_4_and_are_printed_and_reported(tmp_path, capsys):
    spec = synthetic.make_project(tmp_path, n_runs=3)
    status = main(["run", str(spec), "--json", str(tmp_path / "r.json"), "--html", str(tmp_path / "r.html"),
                   "--executor", "serial", "--no-cache"])
    out = capsys.readouterr().out
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["summary"]["failed"] == doc["summary"]["errors"] == 0
    assert status == 4 and doc["summary"]["with_warnings"] > 0
    assert "warning" in out and "few-runs: 3 runs" in out
    req = next(r for r in doc["requirements"] if r["warnings"])
    assert req["status"] == "PASS" and all(w["check"] in req["checks"] for w in req["warnings"])
    html = (tmp_path / "r.html").read_text()
    assert 'id="warnings"' in html and "few-runs: 3 runs" in html and "⚠" in html


def test_results_do_not_depend_on_the_working_directory(tmp_path, monkeypatch):
    spec = synthetic.make_project(tmp_path / "p")
    docs = []
    for cwd in (tmp_path, tmp_path / "p", Path(os.sep)):
        monkeypatch.chdir(cwd)
        out = tmp_path / f"r{len(docs)}.json"
        main(["run", str(spec.relative_to(cwd) if cwd != Path(os.sep) else spec), "--json", str(out),
              "--html", str(tmp_path / "r.html"), "--executor", "serial"])
        docs.append(json.loads(out.read_text()))
    assert docs[0] == docs[1] == docs[2]
    assert docs[0]["spec"]["path"] == "spec.yaml"


@settings(max_examples=25, deadline=None)
@given(st.integers(2, 12), st.floats(0.8, 0.995))
def test_the_warning_threshold_follows_the_factor(n, confidence):
    check = {"verdict": "PASS", "experiment": {"n": n}, "bounds": {"lower": 0.0, "upper": 1.0},
             "simulation": {"value": 0.5}}
    crit.annotate(check, confidence)
    warned = any(w["code"] == "few-runs" for w in check["warnings"])
    assert warned == (crit.t_widening(n, confidence) >= crit.FEW_RUNS_FACTOR)
