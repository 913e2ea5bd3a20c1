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


def _steered_runs(n: int = 4, ratio: float = 16.0, rwa_factor: float = 1.0, swa_factor: float = 1.0):
    """Runs of a sine steer with a road-wheel angle ``swa / ratio``; the factors spoil one unit."""
    from vdspec.data.runs import Run

    t = 0.01 * np.arange(1000)
    runs = []
    for k in range(n):
        swa = np.radians(30.0 + k) * np.sin(2 * np.pi * 0.5 * t)
        runs.append(Run(f"run{k + 1:02d}", Path(f"run{k + 1:02d}.csv"), t,
                        {"steering_wheel_angle": swa * swa_factor, "road_wheel_angle": swa / ratio * rwa_factor}))
    return runs


def test_a_steering_ratio_of_a_car_is_silent():
    from vdspec.data.plausibility import plausibility_warnings, steering_ratio

    runs = _steered_runs()
    assert steering_ratio(runs[0].signals) == pytest.approx(16.0, rel=1e-12)
    assert plausibility_warnings(runs) == []
    assert plausibility_warnings(_steered_runs(ratio=12.0)) == []
    assert plausibility_warnings(_steered_runs(ratio=25.0)) == []


@pytest.mark.parametrize("rwa_factor, swa_factor, ratio, mistake", [
    (np.pi / 180, 1.0, 916.7, "deg and rad mixed up (a factor of 57.3)"),  # road-wheel rad data declared deg
    (1.0, np.pi / 180, 0.279, "deg and rad mixed up (a factor of 57.3)"),  # steering-wheel rad data declared deg
    (1.0, 1000.0, 1.6e4, "a milli- prefix"),                              # mrad declared rad
])
def test_a_steering_ratio_off_by_a_unit_names_the_mistake(rwa_factor, swa_factor, ratio, mistake):
    from vdspec.data.plausibility import plausibility_warnings

    found = plausibility_warnings(_steered_runs(rwa_factor=rwa_factor, swa_factor=swa_factor))
    assert len(found) == 4  # every run, none out of family
    for run, message, hint in found:
        assert message.startswith(f"run {run.name}: the steering-wheel angle is ")
        assert float(message.split(" is ")[1].split(" ")[0]) == pytest.approx(ratio, rel=2e-3)
        assert "(8-30 expected: a car's steering ratio)" in message and mistake in message
        assert hint == "check the units of steering_wheel_angle and road_wheel_angle in the channel mapping"


def test_one_run_of_another_steering_ratio_is_out_of_family():
    from vdspec.data.plausibility import plausibility_warnings

    runs = _steered_runs()
    odd = _steered_runs(ratio=16.0 / 4)[2]  # the road-wheel angle 4 times too large in run03
    runs[2] = odd
    found = plausibility_warnings(runs)
    assert {r.name for r, _, _ in found} == {"run03"}
    assert [m for _, m, _ in found] == [
        "run run03: the steering-wheel angle is 4 times the road-wheel angle where the wheels are turned (8-30 "
        "expected: a car's steering ratio)",  # no unit of an angle makes 4 a car's ratio
        "run run03 is out of family: its steering ratio is 0.25 times the median of the 4 runs"]
