"""`vdspec diff OLD.json NEW.json` (issue 14, item 4): verdict changes, numbers moved, checks
and requirements added or removed, provenance; exit 1 when a verdict got worse."""

from __future__ import annotations

import copy
import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
import synthetic  # noqa: E402

from vdspec import diff  # noqa: E402
from vdspec.cli import main  # noqa: E402


def _run(spec: Path, out: Path) -> dict:
    main(["run", str(spec), "--json", str(out), "--html", str(out.with_suffix(".html")), "--executor", "serial",
          "--no-cache"])
    return json.loads(out.read_text())


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """The synthetic project run with the true model, then with a gain 20 % too high and an edited
    requirement text."""
    folder = tmp_path_factory.mktemp("diff")
    spec = synthetic.make_project(folder)
    old = _run(spec, folder / "old.json")
    text = spec.read_text()
    k = synthetic.TRUE["K"]
    changed = text.replace(f"K: {k!r}", f"K: {k * 1.2!r}").replace(
        "Gains within the interval plus 5 %.", "Gains within the interval plus 5 % (reviewed).")
    assert changed != text
    spec.write_text(changed)
    new = _run(spec, folder / "new.json")
    return folder, old, new


def test_a_changed_parameter_lists_the_changed_verdicts(pair, capsys):
    folder, old, new = pair
    status = main(["diff", str(folder / "old.json"), str(folder / "new.json"), "--html", str(folder / "d.html"),
                   "--json", str(folder / "d.json")])
    out = capsys.readouterr().out
    result = json.loads((folder / "d.json").read_text())
    worse = [c for c in result["checks"]["changed"] if c["direction"] == "worse"]
    # the gain checks of both signals fail with a 20 % gain error against a 5 % allowance
    nodes = {c["node"] for c in worse}
    assert {"STEP::C-GAIN::yaw_rate::average_of_metrics",
            "STEP::C-GAIN::lateral_acceleration::average_of_metrics"} <= nodes
    assert all(c["old"] == "PASS" and c["new"] == "FAIL" for c in worse)
    assert status == 1 and result["worse"] and "\nverdicts got worse\nHTML: " in out
    gain = next(c for c in worse if c["node"] == "STEP::C-GAIN::yaw_rate::average_of_metrics")
    sim = next(n for n in gain["numbers"] if n["quantity"] == "simulation")
    assert sim["new"] / sim["old"] == pytest.approx(1.2, rel=1e-3)  # the gain of a linear model scales with K
    assert "PASS -> FAIL  STEP::C-GAIN::yaw_rate::average_of_metrics" in out
    prov = {p["what"]: p for p in result["provenance"]}
    assert prov["model parameter K"]["old"] == pytest.approx(synthetic.TRUE["K"])
    assert prov["model parameter K"]["new"] == pytest.approx(synthetic.TRUE["K"] * 1.2)
    assert "spec content (sha256)" in prov and not any(w.startswith("data ") for w in prov)
    req = next(r for r in result["requirements"]["changed"] if r["id"] == "REQ-1")
    assert req["old"] == "PASS" and req["new"] == "FAIL" and req["edited"] == ["text"] and req["direction"] == "worse"
    html = (folder / "d.html").read_text()
    assert "Verdicts got worse." in html and "STEP::C-GAIN::yaw_rate::average_of_metrics" in html
    assert "<script" not in html and "http" not in html.replace("http-equiv", "")


def test_the_same_results_have_no_differences(pair, capsys):
    folder, old, _ = pair
    result = diff.compare(old, copy.deepcopy(old))
    assert result["checks"] == {"changed": [], "moved": [], "added": [], "removed": []}
    assert result["requirements"] == {"changed": [], "added": [], "removed": []}
    assert result["provenance"] == [] and not result["worse"]
    assert main(["diff", str(folder / "old.json"), str(folder / "old.json")]) == 0
    assert capsys.readouterr().out.rstrip().endswith("no verdict got worse")


def test_better_verdicts_exit_0_and_the_direction_is_by_rank(pair):
    _, old, new = pair
    result = diff.compare(new, old)  # back to the true model
    assert result["checks"]["changed"] and all(c["direction"] == "better" for c in result["checks"]["changed"])
    assert not result["worse"]
    assert [diff.CHECK_RANK[v] for v in ("PASS", "N/A", "FAIL", "ERROR")] == [0, 0, 1, 2]


def _one_check(doc: dict) -> dict:
    return doc["maneuvers"][0]["checks"][0]


def test_numbers_moved_beyond_the_threshold_of_the_accepted_width(pair):
    _, old, _ = pair
    new = copy.deepcopy(old)
    check = _one_check(new)
    width = check["bounds"]["upper"] - check["bounds"]["lower"]
    check["simulation"]["value"] += 0.06 * width  # 6 % of the width: moved, same verdict kept
    result = diff.compare(old, new)
    assert [c["node"] for c in result["checks"]["moved"]] == [check["node"]]
    moved = result["checks"]["moved"][0]["numbers"]
    assert moved[0]["quantity"] == "simulation" and moved[0]["share"] == pytest.approx(0.06)
    assert diff.compare(old, new, threshold=0.07)["checks"]["moved"] == []  # below a 7 % threshold


def test_added_and_removed_checks_and_requirements_and_data(pair):
    _, old, _ = pair
    new = copy.deepcopy(old)
    removed = new["maneuvers"][0]["checks"].pop()
    new["maneuvers"][0]["checks"].append({**copy.deepcopy(removed), "node": "STEP::C-NEW::yaw_rate::edz"})
    new["requirements"].append({"id": "REQ-9", "status": "NOT COVERED", "title": "new"})
    new["provenance"]["data"][0]["sha256"] = "0" * 64
    new["provenance"]["data"].pop()
    result = diff.compare(old, new)
    assert result["checks"]["removed"] == [{"node": removed["node"], "verdict": removed["verdict"]}]
    assert result["checks"]["added"] == [{"node": "STEP::C-NEW::yaw_rate::edz", "verdict": removed["verdict"]}]
    assert result["requirements"]["added"] == [{"id": "REQ-9", "status": "NOT COVERED"}]
    whats = [p["what"] for p in result["provenance"]]
    first, last = old["provenance"]["data"][0]["path"], old["provenance"]["data"][-1]["path"]
    assert f"data {first} (sha256)" in whats and f"data {last}" in whats
    assert not result["worse"]  # additions and removals are listed, not judged


@pytest.mark.parametrize("content, needle", [
    (None, "no such file"),
    ("{not json", "not JSON"),
    ('{"schema": "something-else"}', "not a vdspec results document"),
    ("[1, 2]", "not a vdspec results document"),
])
def test_bad_inputs_are_one_message_and_exit_2(tmp_path, capsys, pair, content, needle):
    folder, _, _ = pair
    bad = tmp_path / "bad.json"
    if content is not None:
        bad.write_text(content)
    assert main(["diff", str(bad), str(folder / "new.json")]) == 2
    err = capsys.readouterr().err
    assert needle in err and str(bad) in err and "Traceback" not in err


@pytest.mark.parametrize("threshold", ["five", "-1 %", "nan"])
def test_a_bad_threshold_is_a_usage_error(pair, capsys, threshold):
    folder, _, _ = pair
    assert main(["diff", str(folder / "old.json"), str(folder / "new.json"), "--threshold", threshold]) == 2
    assert "--threshold" in capsys.readouterr().err


def test_threshold_as_percent_or_fraction(pair, capsys):
    folder, _, _ = pair
    main(["diff", str(folder / "old.json"), str(folder / "new.json"), "--threshold", "10 %"])
    a = capsys.readouterr().out
    main(["diff", str(folder / "old.json"), str(folder / "new.json"), "--threshold", "0.1"])
    assert capsys.readouterr().out == a and "beyond 10 % of the" in a


def test_a_baseline_compares_with_a_run(tmp_path, capsys):
    """CI: the reviewed baseline against the new results; a verdict worse than accepted fails."""
    spec = synthetic.make_project(tmp_path)
    _run(spec, tmp_path / "r.json")
    assert main(["accept", str(spec), "--results", str(tmp_path / "r.json")]) == 0
    accepted = tmp_path / "spec.baseline.json"
    assert main(["diff", str(accepted), str(tmp_path / "r.json")]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == "no verdict got worse"
    k = synthetic.TRUE["K"]
    spec.write_text(spec.read_text().replace(f"K: {k!r}", f"K: {k * 1.2!r}"))
    _run(spec, tmp_path / "r.json")
    capsys.readouterr()
    assert main(["diff", str(accepted), str(tmp_path / "r.json")]) == 1
    out = capsys.readouterr().out
    assert "PASS -> FAIL  STEP::C-GAIN::yaw_rate::average_of_metrics" in out
    assert "model parameter" not in out  # a baseline records the document only
    assert "requirements:\n  PASS -> FAIL  REQ-1" in out and "edited" not in out
