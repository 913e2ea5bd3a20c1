"""The step-steer pipeline end to end on the synthetic project: invariances of the whole chain."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import synthetic  # noqa: E402

from vdspec.results import validate  # noqa: E402
from vdspec.spec import load_spec  # noqa: E402

DT = 0.01
TIMES = ("peak_time",)


def _metrics(doc) -> dict:
    runs = doc["maneuvers"][0]["runs"]
    return {(r["name"], src, sig, m): v
            for r in runs for src, by_sig in r["metrics"].items()
            for sig, by_m in by_sig.items() for m, v in by_m.items()}


def _transform(folder: Path, fn) -> None:
    for path in sorted((folder / "runs").glob("run*.csv")):
        frame = pd.read_csv(path)
        fn(frame).to_csv(path, index=False, float_format="%.6f")


@pytest.fixture
def base(tmp_path):
    spec = synthetic.make_project(tmp_path / "base")
    return _metrics(validate(load_spec(spec)))


def test_time_shift_by_whole_samples_changes_nothing(tmp_path, base):
    spec = synthetic.make_project(tmp_path / "shifted")
    _transform(spec.parent, lambda f: f.assign(t=f.t + 13.37))
    shifted = _metrics(validate(load_spec(spec)))
    assert shifted.keys() == base.keys()
    for key, value in base.items():
        assert shifted[key] == pytest.approx(value, rel=1e-9, abs=1e-9), key


def test_sub_sample_time_shift_moves_times_by_less_than_a_sample(tmp_path, base):
    spec = synthetic.make_project(tmp_path / "shifted")
    _transform(spec.parent, lambda f: f.assign(t=f.t + 0.0043))
    shifted = _metrics(validate(load_spec(spec)))
    for key, value in base.items():
        if value is None:
            assert shifted[key] is None, key
        elif key[3] in TIMES:
            # the grid is re-sampled by linear interpolation: a time moves by less than dt
            assert abs(shifted[key] - value) < DT, key
        else:
            # gains average ~100 samples of re-interpolated noise (0.1 deg/s on 12 deg/s)
            assert shifted[key] == pytest.approx(value, rel=2e-3), key


def test_right_hand_turn_gives_the_same_gains_and_times(tmp_path, base):
    spec = synthetic.make_project(tmp_path / "mirrored")
    _transform(spec.parent, lambda f: f.assign(SWA=-f.SWA, YawRate=-f.YawRate, Ay=-f.Ay))
    mirrored = _metrics(validate(load_spec(spec)))
    for key, value in base.items():
        if value is None:
            assert mirrored[key] is None, key
        else:
            assert mirrored[key] == pytest.approx(value, rel=1e-6, abs=1e-9), key


def test_true_model_reproduces_the_measured_gain(tmp_path):
    spec = synthetic.make_project(tmp_path / "p")
    doc = validate(load_spec(spec))
    gain = next(c for c in doc["maneuvers"][0]["checks"]
                if c["node"] == "STEP::C-GAIN::yaw_rate::average_of_metrics")
    # the runs scatter the gain by 2 % around K; the model is K itself
    assert gain["simulation"]["value"] == pytest.approx(synthetic.TRUE["K"], rel=1e-3)
    assert gain["experiment"]["lower"] < synthetic.TRUE["K"] < gain["experiment"]["upper"]
    assert gain["verdict"] == "PASS"


def test_a_run_without_a_step_is_left_out_and_named(tmp_path):
    """Issue 12 item 6: the run is left out of every check, named on each; the others judged."""
    spec = synthetic.make_project(tmp_path / "p")
    path = spec.parent / "runs" / "run02.csv"
    frame = pd.read_csv(path)
    frame["SWA"] = np.random.default_rng(0).normal(0, 0.1, len(frame))
    frame.to_csv(path, index=False)
    doc = validate(load_spec(spec))
    m = doc["maneuvers"][0]
    assert m["error"] is None
    assert "ERROR" not in {c["verdict"] for c in m["checks"]}
    for c in m["checks"]:
        excluded = [w for w in c["warnings"] if w["code"] == "run-excluded"]
        assert len(excluded) == 1 and excluded[0]["message"].startswith("run run02 left out: ")
        assert excluded[0]["message"].endswith("the interval is from the other 4 of 5 runs")
    run02 = next(r for r in m["runs"] if r["name"] == "run02")
    assert run02["reference_time"] is None and run02["left_out"]
