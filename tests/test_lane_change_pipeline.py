"""The double-lane-change pipeline (iso3888-1-double-lane-change) end to end on a synthetic
project (tests/synthetic_lane_change.py): two known sine waves through a pure delay and gain, so
the lags, extremum times and values are known; the true model passes, a wrong gain fails the
values only; the three simulation paths of fig. 4.27, alignment (b), the one- against
two-interval comparison (table 4.11); bad runs and bad settings give one clear message."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import synthetic_lane_change as slc  # noqa: E402

from vdspec.maneuvers.lane_change.metrics import EXTREMA, HALVES  # noqa: E402
from vdspec.results import validate  # noqa: E402
from vdspec.spec import check_spec, load_spec  # noqa: E402

K, DELAY = slc.TRUE["K"], slc.TRUE["delay"]
DT = slc.DT


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("lane_change_runs")
    truth = slc.write_runs(folder)
    return folder, truth


def _maneuver(tmp_path, runs, **kw) -> tuple[dict, dict]:
    folder, _ = runs
    spec = slc.make_project(tmp_path / "p", runs_from=folder, **kw)
    assert [str(p) for p in check_spec(spec)] == []
    m = validate(load_spec(spec))["maneuvers"][0]
    return m, {c["node"]: c for c in m["checks"]}


def _true_times(tr: dict) -> tuple[float, float, float, float]:
    """Method (a): r1 at 50 % of E1 (phase pi/6 of wave 1), r2 at 50 % of C (pi/6 of wave 2);
    the output's extrema are the steering's, later by the delay."""
    T1, T2 = 1.0 / tr["f1"], 1.0 / tr["f2"]
    return (T1 / 6 + DELAY, 2 * T1 / 3 + DELAY, T2 / 6 + DELAY, 2 * T2 / 3 + DELAY)


def test_true_model_passes_and_gives_back_the_constructed_metrics(tmp_path, runs):
    m, checks = _maneuver(tmp_path, runs)
    assert m["error"] is None
    expected = ([f"DLC::C-LAG::{s}::{c}[{h}]" for s in ("yaw_rate", "lateral_acceleration")
                 for c in ("average_of_metrics", "metrics_of_average") for h in HALVES]
                + [f"DLC::C-TIME::yaw_rate::{c}[{e}]" for c in ("average_of_metrics", "metrics_of_average")
                   for e in EXTREMA]
                + [f"DLC::C-VALUE::{s}::{c}[{e}]" for s in ("yaw_rate", "lateral_acceleration")
                   for c in ("average_of_metrics", "metrics_of_average") for e in EXTREMA])
    assert list(checks) == expected
    assert {c["verdict"] for c in checks.values()} == {"PASS"}, \
        {n: c["message"] for n, c in checks.items() if c["verdict"] != "PASS"}
    _, truth = runs
    for run, tr in zip(m["runs"], truth, strict=True):
        # the steering's points: E1 < 0 < B, C > 0 > E4 at the constructed times
        pts = run["points"]
        assert pts["extrema_t"] == pytest.approx(tr["extrema_t"], abs=DT)
        assert pts["extrema_value"] == pytest.approx(tr["extrema_value"], rel=0.01)
        sim = run["metrics"]["simulation"]["yaw_rate"]
        exp = run["metrics"]["experiment"]["yaw_rate"]
        # the simulation is a pure delay of the measured steering: lags exact to dt / 50
        for key in ("lag", "lag_1", "lag_2"):
            assert sim[key] == pytest.approx(DELAY, abs=DT / 50)
            assert exp[key] == pytest.approx(DELAY, abs=DT / 2)  # 0.5 % output noise
        for k, t_true in enumerate(_true_times(tr), start=1):
            assert sim[f"extremum_time_{k}"] == pytest.approx(t_true, abs=DT)
            assert exp[f"extremum_time_{k}"] == pytest.approx(t_true, abs=DT)
        for k, v in enumerate(tr["extrema_value"], start=1):
            assert sim[f"extremum_value_{k}"] == pytest.approx(K * v, rel=0.005)
            assert exp[f"extremum_value_{k}"] == pytest.approx(K * v, rel=0.01)
        assert sim["peak_ratio_1"] == pytest.approx(K, rel=0.005)
        assert sim["peak_ratio_2"] == pytest.approx(K, rel=0.005)
        assert sim["peak_ratio_ratio"] == pytest.approx(1.0, rel=0.01)
        ay = run["metrics"]["simulation"]["lateral_acceleration"]
        assert ay["extremum_value_3"] == pytest.approx(slc.VX * sim["extremum_value_3"], rel=1e-6)
    # the averaged signals: two-interval alignment keeps every half's metrics
    avg = m["average"]["simulation"]["yaw_rate"]
    assert avg["lag_1"] == pytest.approx(DELAY, abs=DT / 50)
    assert avg["lag_2"] == pytest.approx(DELAY, abs=DT / 50)
    mean_times = np.mean([_true_times(tr) for tr in truth], axis=0)
    assert [avg[f"extremum_time_{k}"] for k in range(1, 5)] == pytest.approx(list(mean_times), abs=2 * DT)
    # validity range: every extremum passed, so the largest simulated magnitude, that of the
    # averaged simulation (metrics of the average) as in the seed's tables 4.20/4.21
    vr = m["validity_range"]["yaw_rate"]
    assert vr["failed"] == [] and [e["extremum"] for e in vr["passed"]] == list(EXTREMA)
    assert vr["up_to"] == pytest.approx(max(abs(e["magnitude"]) for e in vr["passed"]))
    k = vr["extremum"][-1]
    assert vr["up_to"] == pytest.approx(abs(avg[f"extremum_value_{k}"]))
    assert vr["up_to"] == pytest.approx(K * np.mean([tr["a2"] for tr in truth]), rel=0.02)


def test_series_and_mvw_boxes_per_half(tmp_path, runs):
    m, _ = _maneuver(tmp_path, runs)
    halves = m["series"]["halves"]
    assert len(halves) == 2
    for h in halves:
        t = np.asarray(h["t"])
        assert np.allclose(np.diff(t), DT)
        y = h["yaw_rate"]
        lo, mean, hi = (np.asarray(y[k], float) for k in ("experiment_lower", "experiment_mean",
                                                          "experiment_upper"))
        assert np.all(lo <= mean) and np.all(mean <= hi)
    # each run is cut at its split: half 1 ends before the mean split (after its reference
    # point), half 2 starts after it (before its reference point)
    t1, t2 = np.asarray(halves[0]["t"]), np.asarray(halves[1]["t"])
    assert t1[0] < 0.0 < halves[0]["split"] and t1[-1] <= halves[0]["split"] + DT
    assert halves[1]["split"] < 0.0 < t2[-1] and t2[0] >= halves[1]["split"] - DT
    boxes = m["mvw"]["yaw_rate"]
    assert [b["extremum"] for b in boxes] == [1, 2, 3, 4]
    for b in boxes:
        assert b["t"]["lower"] <= b["t"]["mean"] <= b["t"]["upper"]
        assert b["value"]["lower"] <= b["value"]["mean"] <= b["value"]["upper"]
        assert b["n"] == 6
    # widened by the criteria's average-of-metrics allowances (C-TIME 0.05 s, C-VALUE 5 % of
    # each bound) into the accepted window
    for b in boxes:
        acc = b["accepted"]
        assert acc["t"]["lower"] == pytest.approx(b["t"]["lower"] - 0.05)
        assert acc["t"]["upper"] == pytest.approx(b["t"]["upper"] + 0.05)
        assert acc["value"]["lower"] == pytest.approx(b["value"]["lower"] - 0.05 * abs(b["value"]["lower"]))
        assert acc["value"]["upper"] == pytest.approx(b["value"]["upper"] + 0.05 * abs(b["value"]["upper"]))
    # the box of extremum 1 holds the per-run extremum times around their mean
    times = [r["metrics"]["experiment"]["yaw_rate"]["extremum_time_1"] for r in m["runs"]]
    assert boxes[0]["t"]["mean"] == pytest.approx(np.mean(times))


def test_wrong_gain_fails_the_values_and_keeps_the_timing(tmp_path, runs):
    # 10 % too much gain: beyond the runs' scatter (about +-3 %) plus 5 % of the bound
    m, checks = _maneuver(tmp_path, runs, model_params={"gain": 1.10})
    for node, c in checks.items():
        expected = "FAIL" if "::C-VALUE::" in node else "PASS"
        assert c["verdict"] == expected, (node, c["message"])
    # the message speaks the tables' display unit: deg/s for the yaw rate, m/s^2 for ay
    c = checks["DLC::C-VALUE::yaw_rate::metrics_of_average[extremum3]"]
    k = 180.0 / np.pi
    assert c["message"] == (f"simulation {c['simulation']['value'] * k:.6g} deg/s is above the upper "
                            f"bound {c['bounds']['upper'] * k:.6g} deg/s")
    assert " m/s^2 is " in checks["DLC::C-VALUE::lateral_acceleration::metrics_of_average[extremum3]"]["message"]
    vr = m["validity_range"]["yaw_rate"]
    assert vr["up_to"] is None and vr["passed"] == []
    assert [e["extremum"] for e in vr["failed"]] == list(EXTREMA)


def test_extra_delay_fails_the_lags(tmp_path, runs):
    _, checks = _maneuver(tmp_path, runs, model_params={"delay": DELAY + 0.08})
    lag = [c for n, c in checks.items() if "::C-LAG::" in n]
    assert {c["verdict"] for c in lag} == {"FAIL"}
    c = checks["DLC::C-LAG::yaw_rate::metrics_of_average[half2]"]
    assert c["simulation"]["value"] == pytest.approx(DELAY + 0.08, abs=DT / 50)


EDZ = """\
  - id: C-EDZ
    verifies: [REQ-1, REQ-2]
    metric: edz
    signals: [yaw_rate]
    allowance: 5 %
"""


def test_edz_is_judged_per_half_only_when_asked(tmp_path, runs):
    m, checks = _maneuver(tmp_path, runs, criteria=EDZ)
    assert list(checks) == ["DLC::C-EDZ::yaw_rate::edz[half1]", "DLC::C-EDZ::yaw_rate::edz[half2]"]
    assert {c["verdict"] for c in checks.values()} == {"PASS"}
    assert all(c["edz"]["samples"] > 100 for c in checks.values())
    _, wrong = _maneuver(tmp_path / "w", runs, criteria=EDZ, model_params={"gain": 1.15})
    assert {c["verdict"] for c in wrong.values()} == {"FAIL"}


def test_one_interval_and_averaged_input_paths(tmp_path, runs):
    two, _ = _maneuver(tmp_path / "two", runs)
    one, checks_one = _maneuver(tmp_path / "one", runs, analysis="analysis: {path: one-interval}\n")
    # fig. 4.29: the averaged signals are assessed, there is no average of metrics
    assert {c["comparison"] for c in checks_one.values()} == {"metrics_of_average"}
    assert {c["verdict"] for c in checks_one.values()} == {"PASS"}
    # per-run metrics do not depend on the path; the averages of the second half do
    assert one["runs"][0]["metrics"] == two["runs"][0]["metrics"]
    a1 = one["average"]["experiment"]["yaw_rate"]
    a2 = two["average"]["experiment"]["yaw_rate"]
    assert a1["extremum_value_1"] == pytest.approx(a2["extremum_value_1"], rel=1e-9)
    assert abs(a1["extremum_value_3"]) < abs(a2["extremum_value_3"])  # smeared (fig. 4.31)
    # the one-interval average is split at the mean split: the halves meet, nothing is left out
    h1, h2 = one["series"]["halves"]
    ref2 = np.mean([r["points"]["references"][1] - r["points"]["references"][0] for r in one["runs"]])
    assert h2["t"][0] + ref2 - h1["t"][-1] == pytest.approx(0.0, abs=DT + 1e-9)
    # extremum times of the average from the second reference point, like the runs'
    times_3 = [r["metrics"]["experiment"]["yaw_rate"]["extremum_time_3"] for r in one["runs"]]
    assert a1["extremum_time_3"] == pytest.approx(np.mean(times_3), abs=0.1)
    # the MVW of extremum 3 on the one-interval axis: same centre, wider (the middles differ)
    b1, b2 = one["mvw"]["yaw_rate"][2]["t"], two["mvw"]["yaw_rate"][2]["t"]
    assert b1["mean"] == pytest.approx(b2["mean"], abs=1e-9)
    assert b1["upper"] - b1["lower"] > 2 * (b2["upper"] - b2["lower"])
    avg, checks = _maneuver(tmp_path / "avg", runs, analysis="analysis: {path: averaged-input}\n")
    assert {c["comparison"] for c in checks.values()} == {"metrics_of_average"}
    assert {c["verdict"] for c in checks.values()} == {"PASS"}, \
        {n: c["message"] for n, c in checks.items() if c["verdict"] != "PASS"}
    assert avg["runs"][0]["metrics"]["simulation"]["yaw_rate"] == {}
    assert avg["average"]["simulation"]["yaw_rate"]["lag_1"] == pytest.approx(DELAY, abs=DT / 50)


def test_alignment_b_puts_extrema_on_both_sides_of_the_reference(tmp_path, runs):
    m, checks = _maneuver(tmp_path, runs, analysis="analysis: {alignment: b}\n")
    assert {c["verdict"] for c in checks.values()} == {"PASS"}
    _, truth = runs
    for run, tr in zip(m["runs"], truth, strict=True):
        T1 = 1.0 / tr["f1"]
        # (b): r1 at the mean of E1 and B, the zero crossing half a period into wave 1
        sim = run["metrics"]["simulation"]["yaw_rate"]
        assert sim["extremum_time_1"] == pytest.approx(DELAY - T1 / 4, abs=DT)
        assert sim["extremum_time_1"] < 0.0 < sim["extremum_time_2"]


def test_interval_comparison_of_table_4_11(tmp_path, runs):
    m, _ = _maneuver(tmp_path, runs, analysis="analysis: {compare_intervals: true}\n")
    iv = m["intervals"]
    one, two = iv["one_interval"], iv["two_intervals"]
    assert np.asarray(two["runs"]).shape == (6, len(two["t"]))
    _, truth = runs
    a2 = np.mean([tr["a2"] for tr in truth])
    assert two["extremum_3"]["value"] == pytest.approx(a2, rel=0.02)
    # times from the second reference point: C is T2/6 after the 50 % point of method (a)
    assert two["extremum_3"]["t"] == pytest.approx(np.mean([1 / (6 * tr["f2"]) for tr in truth]), abs=2 * DT)
    assert two["extremum_4"]["t"] == pytest.approx(np.mean([2 / (3 * tr["f2"]) for tr in truth]), abs=2 * DT)
    assert one["extremum_3"]["value"] < two["extremum_3"]["value"]
    assert one["extremum_4"]["value"] > two["extremum_4"]["value"]  # negative, smaller magnitude
    plain, _ = _maneuver(tmp_path / "plain", runs)
    assert "intervals" not in plain


def test_time_shift_of_the_runs_changes_nothing(tmp_path, runs):
    folder, _ = runs
    shifted = tmp_path / "shifted"
    shifted.mkdir()
    for p in sorted(folder.glob("run*.csv")):
        data = np.loadtxt(p, delimiter=",", skiprows=1)
        data[:, 0] = np.round(data[:, 0] + 7.5, 10)  # the recorder started 7.5 s earlier
        np.savetxt(shifted / p.name, data, delimiter=",", header="t,swa,r,ay,vx", comments="",
                   fmt="%.8g")
    base, _ = _maneuver(tmp_path / "a", runs)
    moved, _ = _maneuver(tmp_path / "b", (shifted, None))
    for r0, r1 in zip(base["runs"], moved["runs"], strict=True):
        # every run is re-zeroed at its start (vdspec/data/runs.py): the points do not move either
        assert r1["points"]["split"] == pytest.approx(r0["points"]["split"], abs=1e-9)
        assert r1["points"]["references"] == pytest.approx(r0["points"]["references"], abs=1e-9)
        for src in ("experiment", "simulation"):
            for key, v in r0["metrics"][src]["yaw_rate"].items():
                assert r1["metrics"][src]["yaw_rate"][key] == pytest.approx(v, rel=1e-9, abs=1e-9), key
    for src in ("experiment", "simulation"):
        for key, v in base["average"][src]["yaw_rate"].items():
            assert moved["average"][src]["yaw_rate"][key] == pytest.approx(v, rel=1e-9, abs=1e-9), key


def test_moving_the_second_wave_moves_only_the_second_half(tmp_path, runs):
    later = tmp_path / "later"
    slc.write_runs(later, middle_extra=0.2)
    base, _ = _maneuver(tmp_path / "a", runs)
    moved, _ = _maneuver(tmp_path / "b", (later, None))
    for r0, r1 in zip(base["runs"], moved["runs"], strict=True):
        p0, p1 = r0["points"], r1["points"]
        assert p1["references"][0] == pytest.approx(p0["references"][0], abs=1e-9)
        assert p1["references"][1] == pytest.approx(p0["references"][1] + 0.2, abs=DT / 10)
        assert p1["split"] == pytest.approx(p0["split"] + 0.1, abs=DT / 10)
        for src in ("experiment", "simulation"):
            m0, m1 = r0["metrics"][src]["yaw_rate"], r1["metrics"][src]["yaw_rate"]
            for key in ("extremum_time_1", "extremum_value_1", "extremum_time_2", "extremum_value_2",
                        "peak_ratio_1"):
                assert m1[key] == pytest.approx(m0[key], rel=1e-9, abs=1e-9), key
            # relative to its own reference point the second half is where it was, up to the
            # noise that now falls on other samples of the wave (0.5 % of the amplitude)
            tol = DT / 2 if src == "experiment" else DT / 10
            for key in ("extremum_time_3", "extremum_time_4", "lag_2", "lag_1"):
                assert m1[key] == pytest.approx(m0[key], abs=tol), key


def test_a_slower_second_half_fails_only_the_second_half_lags(tmp_path, runs):
    """The model's delay grows by 0.08 s from the steady middle on: lag_2 moves, lag_1 not
    (the half lags take each half's steering; a window bug would mix them)."""
    _, truth = runs
    assert all(tr["t1"] + 1 / tr["f1"] + DELAY < slc.SWITCH < tr["t2"] + DELAY for tr in truth)
    m, checks = _maneuver(tmp_path, runs, model_params={"delay2": DELAY + 0.08, "t_switch": slc.SWITCH})
    for node, c in checks.items():
        if "::C-LAG::" in node:
            assert c["verdict"] == ("FAIL" if node.endswith("[half2]") else "PASS"), (node, c["message"])
    for run in m["runs"]:
        sim = run["metrics"]["simulation"]["yaw_rate"]
        assert sim["lag_1"] == pytest.approx(DELAY, abs=DT / 50)
        assert sim["lag_2"] == pytest.approx(DELAY + 0.08, abs=DT / 50)
        assert sim["lag_ratio"] == pytest.approx((DELAY + 0.08) / DELAY, rel=0.01)
    avg = m["average"]["simulation"]["yaw_rate"]
    assert (avg["lag_1"], avg["lag_2"]) == (pytest.approx(DELAY, abs=DT / 50),
                                            pytest.approx(DELAY + 0.08, abs=DT / 50))


def test_entry_levels_are_taken_off(tmp_path, runs):
    """A steering offset of 3 deg (and the outputs it gives, the model's too): lags, times and
    peak ratios stay, the extremum values move by the offset's response (they are signed values)."""
    folder, _ = runs
    shifted = tmp_path / "offset"
    shifted.mkdir()
    off = np.deg2rad(3.0)
    for p in sorted(folder.glob("run*.csv")):
        d = np.loadtxt(p, delimiter=",", skiprows=1)
        d[:, 1] += 3.0
        d[:, 2] += K * off
        d[:, 3] += slc.VX * K * off
        np.savetxt(shifted / p.name, d, delimiter=",", header="t,swa,r,ay,vx", comments="", fmt="%.8g")
    base, _ = _maneuver(tmp_path / "a", runs)
    moved, _ = _maneuver(tmp_path / "b", (shifted, None))
    for r0, r1 in zip(base["runs"], moved["runs"], strict=True):
        assert r1["points"]["entry_level"] == pytest.approx(r0["points"]["entry_level"] + off, abs=1e-6)
        for src in ("experiment", "simulation"):
            m0, m1 = r0["metrics"][src]["yaw_rate"], r1["metrics"][src]["yaw_rate"]
            for key in ("lag", "lag_1", "lag_2", "peak_ratio_1", "peak_ratio_2"):
                assert m1[key] == pytest.approx(m0[key], rel=1e-4, abs=DT / 100), (src, key)
            for k in range(1, 5):
                assert m1[f"extremum_time_{k}"] == pytest.approx(m0[f"extremum_time_{k}"], abs=DT / 10)
                assert m1[f"extremum_value_{k}"] == pytest.approx(m0[f"extremum_value_{k}"] + K * off, abs=1e-4)


# -- bad runs: one message naming the run ------------------------------------------------
# (issue 12, item 6) a run whose points cannot be found is left out while at least two runs
# remain: `vdspec check` warns, the pipeline names it on every check and judges the others


CUT_HEADER = dict(delimiter=",", header="t,swa,r,ay,vx", comments="", fmt="%.8g")
#: what a check compares: must equal the check of the maneuver without the runs left out
NUMBERS = ("verdict", "message", "experiment", "bounds", "simulation", "error", "allowance", "comparison")


def _bad_files(tmp_path, runs, edits: dict) -> Path:
    """The six runs, ``edits[i](data) -> data`` applied to run i (0-based), in a project."""
    folder, _ = runs
    bad = tmp_path / "bad"
    bad.mkdir()
    for i, p in enumerate(sorted(folder.glob("run*.csv"))):
        if i in edits:
            np.savetxt(bad / p.name, edits[i](np.loadtxt(p, delimiter=",", skiprows=1)), **CUT_HEADER)
        else:
            (bad / p.name).write_bytes(p.read_bytes())
    return slc.make_project(tmp_path / "p", runs_from=bad)


def _checks_without(tmp_path, runs, *left: int) -> dict:
    """The checks of the maneuver on the runs without the ``left`` ones (0-based)."""
    folder, _ = runs
    few = tmp_path / "without"
    few.mkdir()
    for i, p in enumerate(sorted(folder.glob("run*.csv"))):
        if i not in left:
            (few / p.name).write_bytes(p.read_bytes())
    return _maneuver(tmp_path / "w", (few, None))[1]


def _same_numbers_and_named(checks: dict, without: dict, excluded: list[str]) -> None:
    """Every check is the one without the runs left out, with one run-excluded warning per run
    (the ``excluded`` texts, in run order) after its own warnings."""
    assert list(checks) == list(without)
    for node, c in checks.items():
        for key in NUMBERS:
            assert c.get(key) == without[node].get(key), (node, key, c.get(key), without[node].get(key))
        assert c["warnings"] == [*without[node]["warnings"],
                                 *({"code": "run-excluded", "message": e} for e in excluded)], node


def _left_out_run(tmp_path, runs, edit) -> tuple[object, str]:
    """run03 edited: `vdspec check` warns, naming it and its file (before anything is simulated),
    the document is not refused, and the pipeline leaves run03 out of every check with the same
    reason: every check is that of the five other runs. The warning and the reason."""
    spec_path = _bad_files(tmp_path, runs, {2: edit})
    run03 = tmp_path / "p" / "runs" / "run03.csv"
    (p,) = check_spec(spec_path)
    assert p.severity == "warning" and p.location.file == str(run03) and p.hint
    m = validate(load_spec(spec_path))["maneuvers"][0]
    assert m["error"] is None
    r = m["runs"][2]
    assert (r["name"], r["path"], r["points"]) == ("run03", "runs/run03.csv", None)  # relative to the document
    reason = r["left_out"]["yaw_rate"]
    assert r["left_out"] == {"lateral_acceleration": reason, "yaw_rate": reason}
    assert r["metrics"] == {src: {"lateral_acceleration": {}, "yaw_rate": {}} for src in ("experiment", "simulation")}
    assert [x["name"] for x in m["runs"]] == [f"run0{i}" for i in range(1, 7)]
    assert all(x["left_out"] == {} and x["points"] is not None for i, x in enumerate(m["runs"]) if i != 2)
    assert [b["n"] for b in m["mvw"]["yaw_rate"]] == [5, 5, 5, 5]
    # the check's warning and the pipeline's give the same reason
    assert p.message == (f"maneuvers[0].runs: run run03 ({run03}): {reason}; the analysis leaves this run out "
                         "of every check and judges the other 5 of 6 runs")
    checks = {c["node"]: c for c in m["checks"]}
    _same_numbers_and_named(checks, _checks_without(tmp_path, runs, 2),
                            [f"run run03 left out: {reason}; the interval is from the other 5 of 6 runs"])
    assert {c["verdict"] for c in checks.values()} == {"PASS"}
    assert all(c["experiment"]["n"] == 5 for n, c in checks.items() if "::average_of_metrics[" in n)
    return p, reason


def _refused_run(tmp_path, runs, edit) -> tuple[list, dict]:
    """run03 edited so that the maneuver cannot be analysed: `vdspec check` errs (before anything
    is simulated), and the pipeline run on the same files (past the check) turns it into ERROR
    checks with the same text."""
    import dataclasses

    from vdspec.results import analyse_maneuver

    folder, _ = runs
    spec_path = _bad_files(tmp_path, runs, {2: edit})
    problems = [p for p in check_spec(spec_path) if p.severity == "error"]
    assert len(problems) == 1, [str(p) for p in problems]
    good = load_spec(slc.make_project(tmp_path / "good", runs_from=folder))
    maneuver = dataclasses.replace(good.maneuvers[0], runs=tuple(sorted((tmp_path / "p" / "runs").glob("run*.csv"))))
    m = analyse_maneuver(good, maneuver)
    assert {c["verdict"] for c in m["checks"]} == {"ERROR"}
    assert all(c["message"] == m["error"] for c in m["checks"])
    assert problems[0].message.split(": ", 1)[1] in m["error"]
    return problems, m


def test_run_without_entry_steady_state(tmp_path, runs):
    def start_in_the_wave(d):
        d = d[d[:, 0] >= 2.75].copy()  # the record starts inside the first wave
        d[:, 0] = np.round(d[:, 0] - d[0, 0], 10)
        return d
    p, reason = _left_out_run(tmp_path, runs, start_in_the_wave)
    assert reason.startswith("no entry steady state: ")
    assert "the run does not start with straight driving before the first lane change" in reason


def test_run_with_one_lane_change_only(tmp_path, runs):
    def no_second_wave(d):
        d = d.copy()
        t = d[:, 0]
        late = t > 5.0
        d[late, 1:4] = d[late, 1:4] * 0.0 + np.array([0.0, 0.0, 0.0]) + d[late, 1:4] * 0.002
        return d
    p, reason = _left_out_run(tmp_path, runs, no_second_wave)
    assert reason.startswith("fewer than four extrema in the steering-wheel angle: no second lane change after B")


def test_run_cut_before_the_exit(tmp_path, runs):
    _, truth = runs
    e4 = truth[2]["extrema_t"][3]
    p, reason = _left_out_run(tmp_path, runs, lambda d: d[d[:, 0] <= e4 + 0.1])
    assert reason.startswith("the run ends before the exit: after the last extremum E4 at ")
    assert p.hint == "record until the vehicle drives straight in the exit lane"


def test_vdspec_check_finds_the_bad_runs_before_any_simulation(tmp_path, runs):
    """A run cut before the exit is left out (a warning), a run changing lanes the other way
    still blocks the maneuver (an error); both are named before anything is simulated."""
    import dataclasses

    from vdspec.results import analyse_maneuver

    folder, truth = runs

    def flip(d):
        d[:, 1:4] *= -1.0  # run05 changes lanes the other way
        return d

    spec = _bad_files(tmp_path, runs, {2: lambda d: d[d[:, 0] <= truth[2]["extrema_t"][3] + 0.1], 4: flip})
    problems = check_spec(spec)
    assert [p.severity for p in problems] == ["error", "warning"], [str(p) for p in problems]
    flip_p, cut = problems
    run03 = tmp_path / "p" / "runs" / "run03.csv"
    assert cut.location.file == str(run03)
    assert cut.message.startswith(f"maneuvers[0].runs: run run03 ({run03}): the run ends before the exit: ")
    # (the count that ends the warning, "judges the other 5 of 6 runs", is not asserted here: with
    # run05 blocking the maneuver no run is judged)
    assert "; the analysis leaves this run out of every check and judges the other " in cut.message
    assert "run run05" in flip_p.message and "starts the lane change with a positive" in flip_p.message
    assert "lane changes of different directions cannot be averaged" in flip_p.message
    assert "run03" not in flip_p.message
    # past the check the direction still ERRORs the whole maneuver, with the check's text
    good = load_spec(slc.make_project(tmp_path / "good", runs_from=folder))
    maneuver = dataclasses.replace(good.maneuvers[0], runs=tuple(sorted((tmp_path / "p" / "runs").glob("*.csv"))))
    m = analyse_maneuver(good, maneuver)
    assert flip_p.message.split(": ", 1)[1] in m["error"]
    assert {c["verdict"] for c in m["checks"]} == {"ERROR"} and all(c["message"] == m["error"] for c in m["checks"])


def test_mirrored_run_cannot_be_averaged(tmp_path, runs):
    def mirror(d):
        d = d.copy()
        d[:, 1:4] *= -1.0
        return d
    (p,), m = _refused_run(tmp_path, runs, mirror)
    assert "run run03" in p.message and "cannot be averaged" in p.message


def test_a_sign_convention_mismatch_is_an_error_not_a_fail(tmp_path, runs):
    """The measured yaw rate negated (another axis convention): its checks cannot be judged;
    one message says why; the lateral acceleration is judged as before."""
    folder, _ = runs
    flipped = tmp_path / "flipped"
    flipped.mkdir()
    for p in sorted(folder.glob("run*.csv")):
        d = np.loadtxt(p, delimiter=",", skiprows=1)
        d[:, 2] *= -1.0
        np.savetxt(flipped / p.name, d, delimiter=",", header="t,swa,r,ay,vx", comments="", fmt="%.8g")
    spec = slc.make_project(tmp_path / "p", runs_from=flipped)
    # `vdspec check` warns about every run (vdspec/data/plausibility.py), and the warning goes onto every check
    sign = ("the steering-wheel angle and the yaw rate have opposite signs where the car turns (ISO 8855: both "
            "positive to the left)")
    problems = check_spec(spec)
    assert [(p.severity, p.code, p.message) for p in problems] == \
        [("warning", "implausible", f"maneuvers[0].runs: run run0{i}: {sign}") for i in range(1, 7)]
    m = validate(load_spec(spec))["maneuvers"][0]
    checks = {c["node"]: c for c in m["checks"]}
    assert m["error"] is None
    for node, c in checks.items():
        assert [w["message"] for w in c["warnings"] if w["code"] == "implausible"] == \
            [f"run run0{i}: {sign}; flip the sign of one of them in the mapping (scale: -1)" for i in range(1, 7)]
        if "::yaw_rate::" in node:
            assert c["verdict"] == "ERROR", node
            assert c["message"].startswith("the measured and the simulated yaw_rate have opposite signs")
        else:
            assert c["verdict"] == "PASS", (node, c["message"])


def test_every_bad_run_is_named_at_once(tmp_path, runs):
    """run02 and run05 stop before the second lane change ends: both named at once, by `vdspec
    check` (warnings) and on every check of the pipeline, which judges the four other runs; with
    five of six runs bad fewer than two remain: the check errs on each and the pipeline names them
    all in one error."""
    import dataclasses

    from vdspec.results import analyse_maneuver

    folder, truth = runs

    def cut(i):
        return lambda d: d[d[:, 0] <= truth[i]["extrema_t"][3] + 0.1]

    spec = _bad_files(tmp_path, runs, {i: cut(i) for i in (1, 4)})
    problems = check_spec(spec)
    assert {p.severity for p in problems} == {"warning"}
    assert sorted(p.location.file.rsplit("/", 1)[1] for p in problems) == ["run02.csv", "run05.csv"]
    assert all(p.message.endswith("; the analysis leaves this run out of every check and judges the other 4 of 6 runs")
               for p in problems)
    # the pipeline, past the check, names both on every check and judges the other four
    m = validate(load_spec(spec))["maneuvers"][0]
    assert m["error"] is None
    reasons = {r["name"]: r["left_out"].get("yaw_rate") for r in m["runs"]}
    assert [n for n, r in reasons.items() if r is not None] == ["run02", "run05"]
    assert all(reasons[n].startswith("the run ends before the exit: ") for n in ("run02", "run05"))
    for p in problems:
        name = p.location.file.rsplit("/", 1)[1][:-4]
        assert p.message == (f"maneuvers[0].runs: run {name} ({p.location.file}): {reasons[name]}; the analysis "
                             "leaves this run out of every check and judges the other 4 of 6 runs")
    _same_numbers_and_named({c["node"]: c for c in m["checks"]}, _checks_without(tmp_path, runs, 1, 4),
                            [f"run {n} left out: {reasons[n]}; the interval is from the other 4 of 6 runs"
                             for n in ("run02", "run05")])

    # five of six: fewer than two runs remain
    few = tmp_path / "five"
    few.mkdir()
    spec = _bad_files(few, runs, {i: cut(i) for i in (0, 1, 2, 4, 5)})
    problems = check_spec(spec)
    assert {p.severity for p in problems} == {"error"}
    assert sorted(p.location.file.rsplit("/", 1)[1] for p in problems) == [f"run0{i}.csv" for i in (1, 2, 3, 5, 6)]
    assert all("ends before the exit" in p.message and "leaves this run out" not in p.message for p in problems)
    good = load_spec(slc.make_project(tmp_path / "good", runs_from=folder))
    maneuver = dataclasses.replace(good.maneuvers[0], runs=tuple(sorted((few / "p" / "runs").glob("*.csv"))))
    m = analyse_maneuver(good, maneuver)
    assert m["error"].startswith("error: maneuver DLC: 5 of 6 runs cannot be analysed and an interval needs at "
                                 "least 2: run run01 (")
    for p in problems:  # every run with its file and the check's text
        assert p.message.split(": ", 1)[1] in m["error"]
    assert "run run04" not in m["error"] and m["error"].count("ends before the exit") == 5
    assert {c["verdict"] for c in m["checks"]} == {"ERROR"} and all(c["message"] == m["error"] for c in m["checks"])


# -- settings ---------------------------------------------------------------------------


@pytest.mark.parametrize("analysis, key, text", [
    ("analysis: {alignment: c}\n", "analysis.alignment", "unknown alignment method 'c'"),
    ("analysis: {path: two-interval}\n", "analysis.path", "unknown simulation path 'two-interval'"),
    ("analysis: {wave_fraction: 150 %}\n", "analysis.wave_fraction", "wave_fraction is a share"),
    ("analysis: {max_lag: 0.01 s}\n", "analysis.max_lag", "cover at least two samples (0.02 s), got 0.01 s"),
    ("analysis: {max_lag: -0.5 s}\n", "analysis.max_lag", "must be positive"),
    ("analysis: {wave_fraction: 30}\n", "analysis.wave_fraction", "got 30 (= 3000 %)"),
    ("analysis: {compare_intervals: yes please}\n", "analysis.compare_intervals", "expected true or false"),
])
def test_bad_settings_name_the_key(tmp_path, runs, analysis, key, text):
    folder, _ = runs
    spec = slc.make_project(tmp_path / "p", runs_from=folder, analysis=analysis)
    problems = [p for p in check_spec(spec) if p.severity == "error"]
    assert len(problems) == 1, [str(p) for p in problems]
    assert problems[0].message.startswith(f"maneuvers[0].{key}: ")
    assert text in problems[0].message
    assert problems[0].location.line is not None


@pytest.mark.parametrize("path", ["averaged-input", "one-interval"])
def test_averages_only_paths_refuse_average_of_metrics(tmp_path, runs, path):
    folder, _ = runs
    criteria = slc.CRITERIA.replace("    allowance: 0.05 s\n",
                                    "    allowance: 0.05 s\n    compare: [average_of_metrics]\n", 1)
    spec = slc.make_project(tmp_path / "p", runs_from=folder, criteria=criteria,
                            analysis=f"analysis: {{path: {path}}}\n")
    problems = [p for p in check_spec(spec) if p.severity == "error"]
    assert len(problems) == 1
    assert "average_of_metrics compares per-run metrics" in problems[0].message
    assert f"analysis.path: {path}" in problems[0].message
    assert "metrics_of_average" in problems[0].hint


def test_pytest_items_per_part(pytester, runs):
    folder, _ = runs
    spec = slc.make_project(pytester.path, runs_from=folder)
    result = pytester.runpytest(str(spec), "-q")
    result.assert_outcomes(passed=32)
    one = pytester.runpytest(f"{spec}::DLC::C-VALUE::yaw_rate::average_of_metrics[extremum3]", "-q")
    one.assert_outcomes(passed=1)
    wrong = slc.make_project(pytester.path / "w", runs_from=folder, model_params={"gain": 1.08})
    failed = pytester.runpytest(str(wrong), "-q", "-k", "C-VALUE and extremum3")
    failed.assert_outcomes(failed=4)
    failed.stdout.fnmatch_lines(["*C-VALUE: Values of the four extrema of yaw_rate, third extremum, "
                                 "average of metrics*"])


def _walk_close(a, b, rel: float, path: str = "") -> int:
    """Every number of ``a`` within ``rel`` of ``b`` (relative to itself, or for a number of a
    series to the series' largest magnitude), everything else equal; returns how many differ."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a, float), np.asarray(b, float)
        assert a.shape == b.shape, path
        scale = float(np.nanmax(np.abs(a))) if np.isfinite(a).any() else 0.0
        np.testing.assert_allclose(b, a, rtol=rel, atol=rel * scale, equal_nan=True, err_msg=path)
        return int(np.count_nonzero((a != b) & ~(np.isnan(a) & np.isnan(b))))
    if isinstance(a, dict):
        assert set(a) == set(b), path
        return sum(_walk_close(a[k], b[k], rel, f"{path}.{k}") for k in a)
    if isinstance(a, list | tuple):
        assert len(a) == len(b), path
        if a and all(isinstance(v, float) for v in a):
            return _walk_close(np.array(a), np.array(b), rel, path)
        return sum(_walk_close(u, v, rel, f"{path}[{j}]") for j, (u, v) in enumerate(zip(a, b, strict=True)))
    if isinstance(a, float) and isinstance(b, float):
        if a != b and not (np.isnan(a) and np.isnan(b)):
            assert abs(a - b) <= rel * abs(a), (path, a, b)
            return 1
        return 0
    assert a == b, (path, a, b)
    return 0


def test_closed_form_parabola_moves_no_number_beyond_1e_9(tmp_path, runs, monkeypatch):
    """Issue 9: the vertex refinement's normal equations in closed form instead of `np.polyfit`
    per extremum. Every number of the maneuver's results (metrics, points, averages, series,
    intervals, checks) stays within 1e-9 relative of the polyfit version; verdicts are equal."""
    from test_extrema import _polyfit_vertex

    from vdspec.signals import extrema

    analysis = "analysis: {compare_intervals: true}\n"
    new, _ = _maneuver(tmp_path / "closed", runs, analysis=analysis)
    monkeypatch.setattr(extrema, "_fit", _polyfit_vertex)
    old, _ = _maneuver(tmp_path / "polyfit", runs, analysis=analysis)
    _walk_close(old, new, 1e-9)


@pytest.mark.parametrize("path", ["two-intervals", "one-interval", "averaged-input"])
def test_interval_comparison_reuses_the_analysis_half(tmp_path, runs, monkeypatch, path):
    """`compare_intervals` takes the analysis' own second half for its path (issue 9): the same
    numbers as aligning it again."""
    from vdspec.maneuvers.lane_change import pipeline

    analysis = f"analysis: {{compare_intervals: true, path: {path}}}\n"
    reused, _ = _maneuver(tmp_path / "reused", runs, analysis=analysis)
    original = pipeline.compare_intervals
    monkeypatch.setattr(pipeline, "compare_intervals", lambda preps, dt, known=None: original(preps, dt))
    again, _ = _maneuver(tmp_path / "again", runs, analysis=analysis)
    assert _walk_close(again["intervals"], reused["intervals"], 0.0) == 0
