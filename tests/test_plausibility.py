"""Physical plausibility of measured runs (issue 10, item 4): each warning is triggered by its
fault, names the run and the likely mistake, reaches the checks (exit status, report), and is
silent on the bundled examples."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import synthetic  # noqa: E402

from vdspec.cli import main  # noqa: E402
from vdspec.data.plausibility import likely_mistake  # noqa: E402
from vdspec.spec.loader import check_spec  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _implausible(spec: Path) -> list:
    return [p for p in check_spec(spec) if p.code == "implausible"]


def _break(folder: Path, run: str, column: str, factor: float) -> None:
    path = folder / "runs" / f"{run}.csv"
    frame = pd.read_csv(path)
    frame[column] = frame[column] * factor
    frame.to_csv(path, index=False, float_format="%.6f")


@pytest.mark.parametrize("spec", ["compact_car.yaml", "track_log.yaml"])
def test_silent_on_the_bundled_examples(spec):
    assert _implausible(ROOT / "requirements" / spec) == []


def test_silent_on_the_synthetic_project(tmp_path):
    assert _implausible(synthetic.make_project(tmp_path)) == []


def test_a_steering_column_57_times_too_small_is_out_of_family(tmp_path):
    """The issue's case: rad data declared deg in one run turned FAILs into PASSes."""
    spec = synthetic.make_project(tmp_path)
    _break(tmp_path, "run03", "SWA", np.pi / 180)  # degrees written as radians
    found = _implausible(spec)
    assert {p.severity for p in found} == {"warning"} and found
    assert all("run run03 is out of family" in p.message for p in found)
    assert any("yaw rate / steering-wheel angle is 57.3 times the median of the 5 runs; deg and rad mixed up "
               "(a factor of 57.3)?" in p.message for p in found)
    assert all(p.location.file.endswith("run03.csv") and p.path == "maneuvers[0].runs" for p in found)


@pytest.mark.parametrize("column, factor, mistake", [
    ("Ay", 1 / 9.80665, "g and m/s^2 mixed up"),      # g data declared m/s^2
    ("vx", 3.6, "km/h and m/s mixed up"),            # m/s data declared km/h (a factor 3.6 off)
    ("YawRate", 180 / np.pi, "deg and rad mixed up"),
])
def test_a_unit_mistake_in_every_run_breaks_the_kinematics(tmp_path, column, factor, mistake):
    spec = synthetic.make_project(tmp_path)
    for i in range(1, 6):
        _break(tmp_path, f"run{i:02d}", column, factor)
    found = [p for p in _implausible(spec) if "times speed x yaw rate" in p.message]
    assert len(found) == 5  # every run, none out of family (they agree with each other)
    # a_y / (v r) is about 1 on the intact runs (0.95-1.05 on these): the fault divides it by its factor
    expected = {"Ay": 1 / 9.80665, "vx": 1 / 3.6, "YawRate": np.pi / 180}[column]
    for p in found:
        k = float(p.message.split("the lateral acceleration is ")[1].split(" ")[0])
        assert k == pytest.approx(expected, rel=0.1)
        assert mistake in p.message


def test_a_flipped_yaw_rate_sign_is_named(tmp_path):
    spec = synthetic.make_project(tmp_path)
    _break(tmp_path, "run02", "YawRate", -1.0)
    found = [p.message for p in _implausible(spec) if "opposite signs" in p.message]
    assert found == ["maneuvers[0].runs: run run02: the steering-wheel angle and the yaw rate have opposite signs "
                     "where the car turns (ISO 8855: both positive to the left)"]


def test_the_warning_reaches_every_check_and_the_exit_status(tmp_path, capsys):
    spec = synthetic.make_project(tmp_path)
    _break(tmp_path, "run03", "SWA", np.pi / 180)
    out = tmp_path / "r.json"
    status = main(["run", str(spec), "--json", str(out), "--html", str(tmp_path / "r.html"),
                   "--executor", "serial", "--no-cache"])
    doc = json.loads(out.read_text())
    checks = [c for m in doc["maneuvers"] for c in m["checks"]]
    assert all(any(w["code"] == "implausible" and "run run03 is out of family" in w["message"]
                   for w in c["warnings"]) for c in checks)
    assert status in (1, 3, 4) and status != 0  # never a plain pass
    assert "run run03 is out of family" in (tmp_path / "r.html").read_text()


@pytest.mark.parametrize("factor, expected", [(57.3, "deg and rad"), (1 / 57.3, "deg and rad"), (3.55, "km/h"),
                                              (0.102, "g and m/s^2"), (1000.0, "milli"), (2.0, ""), (20.0, "")])
def test_likely_mistake(factor, expected):
    text = likely_mistake(factor)
    assert (expected in text) if expected else text == ""
