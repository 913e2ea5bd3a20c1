"""The command line: check and run, exit codes and messages."""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import synthetic  # noqa: E402

from vdspec.cli import main  # noqa: E402


def test_check_clean_spec_exits_0(tmp_path, capsys):
    spec = synthetic.make_project(tmp_path)
    assert main(["check", str(spec)]) == 0
    assert capsys.readouterr().out.strip().endswith(": ok")


def test_check_prints_every_problem_with_location_and_exits_2(tmp_path, capsys):
    spec = synthetic.make_project(tmp_path)
    text = spec.read_text().replace("verifies: [REQ-2]", "verifies: [REQ-9]", 1)
    text = text.replace("allowance: 5 %", "allowance: 5 parsecs", 1)
    spec.write_text(text)
    assert main(["check", str(spec)]) == 2
    out = capsys.readouterr().out
    lines = [line for line in out.splitlines() if ": error: " in line]
    assert any("REQ-9" in line for line in lines), out
    assert any("parsecs" in line for line in lines), out
    for line in lines:
        location = line.split(": error: ")[0]
        file, row, col = location.rsplit(":", 2)
        assert file == str(spec) and int(row) > 0 and int(col) > 0
    assert "hint:" in out


def test_run_writes_json_and_html_and_exit_status_follows_verdicts(tmp_path, capsys):
    spec = synthetic.make_project(tmp_path / "good")
    assert main(["run", str(spec), "--json", str(tmp_path / "r.json"), "--html", str(tmp_path / "r.html")]) == 0
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["summary"]["failed"] == 0 and doc["summary"]["checks"] == 7
    assert (tmp_path / "r.html").read_text().lstrip().lower().startswith("<!doctype html")
    bad = synthetic.make_project(tmp_path / "bad", model_params={"K": 0.36})
    assert main(["run", str(bad), "--json", str(tmp_path / "b.json"), "--html", str(tmp_path / "b.html")]) == 1
    assert "FAIL" in capsys.readouterr().out


def test_run_on_a_broken_spec_writes_nothing_and_exits_2(tmp_path, capsys):
    spec = synthetic.make_project(tmp_path)
    spec.write_text(spec.read_text().replace("runs: runs/run*.csv", "runs: nowhere/run*.csv"))
    assert main(["run", str(spec), "--json", str(tmp_path / "r.json"), "--html", str(tmp_path / "r.html")]) == 2
    err = capsys.readouterr().err
    assert "nowhere/run*.csv" in err and "Traceback" not in err
    assert not (tmp_path / "r.json").exists() and not (tmp_path / "r.html").exists()
