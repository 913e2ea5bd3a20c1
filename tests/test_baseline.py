"""Content stamps, `vdspec accept` and suspect checks (issue 14, item 4): a check whose criterion
or requirement changed since the reviewed baseline is suspect until accepted again."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
import synthetic  # noqa: E402

from vdspec import baseline  # noqa: E402
from vdspec.cli import main  # noqa: E402
from vdspec.spec.loader import load_spec  # noqa: E402

RUN = ["--executor", "serial", "--no-cache"]


def _run(spec: Path) -> tuple[int, dict]:
    out = spec.parent / "r.json"
    status = main(["run", str(spec), "--json", str(out), "--html", str(spec.parent / "r.html"), *RUN])
    return status, json.loads(out.read_text())


def _accept(spec: Path) -> int:
    return main(["accept", str(spec), "--results", str(spec.parent / "r.json")])


def _suspects(doc: dict) -> dict[str, str]:
    return {c["node"]: w["message"] for m in doc["maneuvers"] for c in m["checks"]
            for w in c["warnings"] if w["code"] == "suspect"}


def _edit(spec: Path, old: str, new: str) -> None:
    text = spec.read_text()
    assert old in text, old
    spec.write_text(text.replace(old, new, 1))


def test_stamps_follow_the_content_not_its_writing(tmp_path):
    spec = synthetic.make_project(tmp_path)
    first = load_spec(spec)
    reqs, crits = baseline.requirement_stamps(first), baseline.criterion_stamps(first)
    assert set(reqs) == {"REQ-1", "REQ-2"} and all(len(s) == 16 for s in reqs.values())
    # the same content written otherwise: units, a comment, the order of keys, quoting
    _edit(spec, "exclude: [-0.1 s, 0.8 s]", "exclude: [-100 ms, 800 ms]  # the step itself")
    _edit(spec, "    title: Gains\n    text: Gains within the interval plus 5 %.",
          "    text: \"Gains within the interval plus 5 %.\"\n    title: Gains")
    again = load_spec(spec)
    assert baseline.requirement_stamps(again) == reqs and baseline.criterion_stamps(again) == crits
    # a changed text, allowance or signal list changes exactly its own stamp
    _edit(spec, "Gains within the interval plus 5 %.", "Gains within the interval plus 4 %.")
    _edit(spec, "allowance: 5 %\n", "allowance: 4 %\n")  # the first: C-GAIN's
    edited = load_spec(spec)
    new_reqs, new_crits = baseline.requirement_stamps(edited), baseline.criterion_stamps(edited)
    assert new_reqs["REQ-1"] != reqs["REQ-1"] and new_reqs["REQ-2"] == reqs["REQ-2"]
    assert new_crits[("STEP", "C-GAIN")] != crits[("STEP", "C-GAIN")]
    assert all(new_crits[k] == crits[k] for k in crits if k[1] != "C-GAIN")


def test_the_review_cycle(tmp_path, capsys):
    spec = synthetic.make_project(tmp_path)
    status, doc = _run(spec)
    assert status == 0 and doc["baseline"] is None  # no baseline yet: nothing is suspect
    assert all(r["stamp"] for r in doc["requirements"])
    assert all(c["criterion_stamp"] for m in doc["maneuvers"] for c in m["checks"])
    assert _accept(spec) == 0
    written = tmp_path / "spec.baseline.json"
    assert "baseline: " + str(written.resolve()) in capsys.readouterr().out
    base = json.loads(written.read_text())
    assert base["schema"] == baseline.SCHEMA and len(base["checks"]) == doc["summary"]["checks"]

    status, doc = _run(spec)
    assert status == 0 and _suspects(doc) == {}
    assert doc["baseline"] == {"path": "spec.baseline.json", "spec_sha256": base["spec"]["sha256"], "suspect": 0,
                               "changed": [], "removed": []}

    # a requirement's text changes: the checks that verify it are suspect, the others are not
    _edit(spec, "Gains within the interval plus 5 %.", "Gains within the interval plus 5 % (reviewed).")
    status, doc = _run(spec)
    suspects = _suspects(doc)
    gain = {c["node"] for m in doc["maneuvers"] for c in m["checks"] if c["criterion"] == "C-GAIN"}
    assert set(suspects) == gain and len(gain) == 4
    assert all(m.startswith("requirement REQ-1 changed since the baseline (spec.baseline.json)")
               for m in suspects.values())
    assert status == 4 and doc["baseline"]["suspect"] == 4  # PASS with warnings
    req = next(r for r in doc["requirements"] if r["id"] == "REQ-1")
    assert req["status"] == "PASS" and {w["code"] for w in req["warnings"]} == {"suspect"}
    html = (tmp_path / "r.html").read_text()
    assert 'id="baseline"' in html and "Suspect checks (4)" in html

    # a criterion changes: its checks are suspect, with the criterion named
    _edit(spec, "exclude: [-0.1 s, 0.8 s]", "exclude: [-0.1 s, 0.9 s]")
    _, doc = _run(spec)
    edz = {n: m for n, m in _suspects(doc).items() if "C-EDZ" in n}
    assert list(edz.values()) == ["criterion C-EDZ changed since the baseline (spec.baseline.json): review the "
                                  "verdict, then vdspec accept"]

    # accepted again: nothing is suspect
    assert _accept(spec) == 0
    status, doc = _run(spec)
    assert status == 0 and _suspects(doc) == {} and doc["baseline"]["suspect"] == 0


def test_new_checks_and_changed_verdicts_against_the_baseline(tmp_path):
    spec = synthetic.make_project(tmp_path)
    _run(spec)
    _accept(spec)
    # the model's gain 20 % too high: verdicts change, stamps do not
    k = synthetic.TRUE["K"]
    _edit(spec, f"K: {k!r}", f"K: {k * 1.2!r}")
    _, doc = _run(spec)
    changed = {c["node"]: (c["old"], c["new"]) for c in doc["baseline"]["changed"]}
    assert changed["STEP::C-GAIN::yaw_rate::average_of_metrics"] == ("PASS", "FAIL")
    assert _suspects(doc) == {}  # a changed model is not a changed requirement: vdspec diff shows it
    html = (tmp_path / "r.html").read_text()
    assert "Verdicts changed since the baseline (" in html
    # a new criterion is suspect until accepted
    _edit(spec, "      - id: C-EDZ\n", "      - id: C-GAIN-2\n        verifies: [REQ-1]\n"
          "        metric: steady_state_gain\n        signals: [yaw_rate]\n        allowance: 5 %\n"
          "      - id: C-EDZ\n")
    _, doc = _run(spec)
    assert {n for n in _suspects(doc) if "C-GAIN-2" in n} == {"STEP::C-GAIN-2::yaw_rate::average_of_metrics",
                                                                 "STEP::C-GAIN-2::yaw_rate::metrics_of_average"}
    assert all("not in the baseline" in m for n, m in _suspects(doc).items() if "C-GAIN-2" in n)


def test_accept_refuses_results_of_another_version_of_the_document(tmp_path, capsys):
    spec = synthetic.make_project(tmp_path)
    _run(spec)
    _edit(spec, "Gains within the interval plus 5 %.", "Gains within the interval plus 6 %.")
    assert _accept(spec) == 2
    err = capsys.readouterr().err
    assert "the results are not of this document as it is now" in err and "vdspec run" in err
    assert not (tmp_path / "spec.baseline.json").exists()


@pytest.mark.parametrize("content, needle", [("{broken", "the baseline is not JSON"),
                                             ('{"schema": "x"}', "not a vdspec baseline")])
def test_a_broken_baseline_stops_the_run_before_anything_is_written(tmp_path, capsys, content, needle):
    spec = synthetic.make_project(tmp_path)
    (tmp_path / "spec.baseline.json").write_text(content)
    status = main(["run", str(spec), "--json", str(tmp_path / "r.json"), "--html", str(tmp_path / "r.html"), *RUN])
    err = capsys.readouterr().err
    assert status == 2 and needle in err and "spec.baseline.json" in err and "Traceback" not in err
    assert not (tmp_path / "r.json").exists() and not (tmp_path / "r.html").exists()


def test_accept_without_results_says_where_it_looked(tmp_path, capsys, monkeypatch):
    spec = synthetic.make_project(tmp_path)
    monkeypatch.chdir(tmp_path)
    assert main(["accept", str(spec)]) == 2
    err = capsys.readouterr().err
    assert "reports/spec.json" in err and "no such file" in err
