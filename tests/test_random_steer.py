"""The random-steer pipeline (iso7401-random-steer) end to end on a synthetic project
(tests/synthetic_random.py): H1 per run on the sine sweep's shared core, the road-wheel angle as
configurable input, the cross-correlation lag; the true model passes, a wrong gain and an extra
delay fail; spec checks of the input signal."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
import synthetic_random  # noqa: E402

from vdspec.results import validate  # noqa: E402
from vdspec.spec import check_spec, load_spec  # noqa: E402

NODES = [
    "RANDOM::C-GAIN::yaw_rate::band",
    "RANDOM::C-GAIN::lateral_acceleration::band",
    "RANDOM::C-PHASE::yaw_rate::band",
    "RANDOM::C-SSG::yaw_rate::average_of_metrics",
    "RANDOM::C-SSG::yaw_rate::metrics_of_average",
    "RANDOM::C-LAG::yaw_rate::average_of_metrics",
    "RANDOM::C-LAG::lateral_acceleration::average_of_metrics",
]


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("random_runs")
    synthetic_random.write_runs(folder)
    return folder


def _checks(tmp_path, runs, **kw) -> tuple[dict, dict]:
    spec = synthetic_random.make_project(tmp_path / "p", runs_from=runs, **kw)
    assert [str(p) for p in check_spec(spec)] == []
    doc = validate(load_spec(spec))
    m = doc["maneuvers"][0]
    assert m["error"] is None
    return m, {c["node"]: c for c in m["checks"]}


def test_true_model_passes_with_the_road_wheel_angle_as_input(tmp_path, runs):
    m, checks = _checks(tmp_path, runs)
    assert list(checks) == NODES
    assert {c["verdict"] for c in checks.values()} == {"PASS"}, \
        {n: c["message"] for n, c in checks.items() if c["verdict"] != "PASS"}
    assert checks["RANDOM::C-GAIN::yaw_rate::band"]["band"]["validity_limit"] == pytest.approx(2.0)
    assert "road_wheel_angle" in m["signals"] and "steering_wheel_angle" not in m["signals"]
    assert len(m["runs"]) == 4
    # H1 of the true system: steady-state gain K = 5 (1/s per rad) within 3 %
    for run in m["runs"]:
        assert run["metrics"]["experiment"]["yaw_rate"]["steady_state_gain"] == pytest.approx(5.0, rel=0.03)
    curves = m["curves"]["yaw_rate"]
    assert curves["coherence"]["min"] and min(curves["coherence"]["min"]) > 0.0
    assert curves["usable_band"][1] == pytest.approx(2.0)


def test_wrong_gain_fails_the_gain_bands_not_the_phase(tmp_path, runs):
    _, checks = _checks(tmp_path, runs, model_params={"gain": 1.2})
    assert checks["RANDOM::C-GAIN::yaw_rate::band"]["verdict"] == "FAIL"
    assert checks["RANDOM::C-GAIN::yaw_rate::band"]["band"]["validity_limit"] is None
    assert checks["RANDOM::C-SSG::yaw_rate::average_of_metrics"]["verdict"] == "FAIL"
    assert checks["RANDOM::C-PHASE::yaw_rate::band"]["verdict"] == "PASS"
    assert checks["RANDOM::C-LAG::yaw_rate::average_of_metrics"]["verdict"] == "PASS"


def test_extra_delay_fails_phase_and_lag(tmp_path, runs):
    _, checks = _checks(tmp_path, runs, model_params={"delay": 0.05})
    phase = checks["RANDOM::C-PHASE::yaw_rate::band"]
    assert phase["verdict"] == "FAIL"
    # 15 deg / (360 deg x 50 ms) = 0.83 Hz, widened by the interval
    assert 0.83 <= phase["band"]["validity_limit"] < 1.0
    lag = checks["RANDOM::C-LAG::yaw_rate::average_of_metrics"]
    assert lag["verdict"] == "FAIL"
    assert lag["simulation"]["value"] - lag["experiment"]["value"] == pytest.approx(0.05, abs=0.01)
    assert checks["RANDOM::C-GAIN::yaw_rate::band"]["verdict"] == "PASS"


def test_time_lag_compares_average_of_metrics_only(tmp_path, runs):
    criteria = synthetic_random.CRITERIA.replace("    compare: [average_of_metrics]\n", "")
    _, checks = _checks(tmp_path, runs, criteria=criteria)   # the default: average_of_metrics
    assert "RANDOM::C-LAG::yaw_rate::average_of_metrics" in checks
    assert "RANDOM::C-LAG::yaw_rate::metrics_of_average" not in checks
    criteria = synthetic_random.CRITERIA.replace(
        "compare: [average_of_metrics]", "compare: [average_of_metrics, metrics_of_average]")
    spec = synthetic_random.make_project(tmp_path / "q", runs_from=runs, criteria=criteria)
    messages = [p.message for p in check_spec(spec)]
    assert any("metrics_of_average does not apply to metric time_lag" in m for m in messages), messages


def test_input_signal_must_be_mapped_and_an_angle(tmp_path):
    folder = tmp_path / "p"
    spec = synthetic_random.make_project(
        folder, analysis="analysis: {input: steering_wheel_angle, f_range: [0.1 Hz, 2 Hz]}\n")
    messages = [p.message for p in check_spec(spec)]
    assert any("the input signal 'steering_wheel_angle' (analysis.input) is not mapped" in m
               for m in messages), messages
    spec.write_text(synthetic_random.spec_text(analysis="analysis: {input: yaw_rate}\n"))
    messages = [p.message for p in check_spec(spec)]
    assert any("the input signal must be one of steering_wheel_angle, road_wheel_angle" in m
               for m in messages), messages
