"""FMVSS 126 sine with dwell (vdspec/maneuvers/sine_with_dwell): the S7.11 events against the
profile's closed form, every metric against analytic truth, properties (time shift, scaling,
mirror), the pipeline on a synthetic project (a right model passes, a wrong one fails), bad
inputs with located messages, and the bundled data against the generator's independent
implementation and its README table."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

sys.path.insert(0, str(Path(__file__).parent))
import synthetic_sine_with_dwell as syn  # noqa: E402

from vdspec.data import Run  # noqa: E402
from vdspec.maneuvers.sine_with_dwell import metrics as M  # noqa: E402
from vdspec.maneuvers.sine_with_dwell import swd_profile  # noqa: E402
from vdspec.maneuvers.sine_with_dwell.pipeline import prepare, validity  # noqa: E402
from vdspec.maneuvers.sine_with_dwell.signals import Events, Processing, find_events  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data" / "sine_with_dwell_80kph"
DT = 0.01
F = 0.7
W = 2 * math.pi * F
T = 1 / F
DWELL = 0.5
T1, T2, T3 = 0.75 * T, 0.75 * T + DWELL, T + DWELL   # dwell start, dwell end, COS (from the start)
P = Processing()
TIMES = {"ratio_1s": 1.0, "ratio_175s": 1.75, "displacement": 1.07}
ANALYSIS = {"times": TIMES}


def grid(duration=7.0):
    return np.round(np.arange(0.0, duration, DT), 10)


def crossing_profile(tau, amp):
    """The S7.9.1 profile whose last quarter continues through zero for 0.1 s (a robot's
    zero crossing) and then returns to zero: COS is a true crossing at T3."""
    u = swd_profile(tau, amp)
    sel = (tau >= T3) & (tau < T3 + 0.1)
    u[sel] = amp * np.sin(W * (tau[sel] - DWELL))
    return u


# --- events against the closed form ------------------------------------------------------------

@pytest.mark.parametrize("amp_deg, start", [(27.15, 1.5), (45.25, 1.437), (120.0, 2.003)])
def test_bos_reversal_and_cos_follow_the_profiles_closed_form(amp_deg, start):
    t = grid()
    amp = math.radians(amp_deg)
    ev = find_events(t, crossing_profile(t - start, amp), start - 0.5, P)
    # linear interpolation of a sine near its zero: error <= w * tan(phase) * dt^2 / 8 (< 1e-5 s here)
    assert ev.direction == 1
    assert ev.bos == pytest.approx(start + math.asin(math.radians(5.0) / amp) / W, abs=2e-5)
    assert ev.reversal == pytest.approx(start + 0.5 * T, abs=1e-6)
    assert ev.cos == pytest.approx(start + T3, abs=1e-6)
    assert ev.amplitude == pytest.approx(amp, rel=1e-12)
    assert ev.dwell[0] >= start + T1 - 0.1 and ev.dwell[1] <= start + T2 + 0.1 + DT
    # the profile that stops at zero (no crossing): COS is the first sample at zero, within one sample
    plain = find_events(t, swd_profile(t - start, amp), start - 0.5, P)
    assert 0.0 <= plain.cos - (start + T3) < DT + 1e-9


def test_a_counter_clockwise_start_mirrors_the_events():
    t = grid()
    amp = math.radians(50.0)
    cw = find_events(t, crossing_profile(t - 1.4, amp), 0.9, P)
    ccw = find_events(t, -crossing_profile(t - 1.4, amp), 0.9, P)
    assert ccw.direction == -1 and cw.direction == 1
    assert (ccw.bos, ccw.reversal, ccw.cos, ccw.amplitude) == pytest.approx((cw.bos, cw.reversal, cw.cos, cw.amplitude))


# --- metrics against analytic truth ------------------------------------------------------------

def first_order_yaw(tau, amp, gain, lag):
    """Exact response of lag * r' = gain * u - r (r(0) = 0) to the S7.9.1 profile ``u``."""
    tau = np.asarray(tau, dtype=float)
    a = 1.0 / math.hypot(1.0, W * lag)
    ph = math.atan(W * lag)

    def part(x, shift):  # particular solution to gain * amp * sin(W (x - shift))
        return gain * amp * a * np.sin(W * (x - shift) - ph)

    r = np.zeros_like(tau)
    s1 = (tau > 0) & (tau < T1)
    r[s1] = part(tau[s1], 0) + (0 - part(0.0, 0)) * np.exp(-tau[s1] / lag)
    r1 = float(part(T1, 0) - part(0.0, 0) * math.exp(-T1 / lag))
    s2 = (tau >= T1) & (tau < T2)
    r[s2] = -gain * amp + (r1 + gain * amp) * np.exp(-(tau[s2] - T1) / lag)
    r2 = -gain * amp + (r1 + gain * amp) * math.exp(-DWELL / lag)
    s3 = (tau >= T2) & (tau < T3)
    r[s3] = part(tau[s3], DWELL) + (r2 - part(T2, DWELL)) * np.exp(-(tau[s3] - T2) / lag)
    r3 = float(part(T3, DWELL) + (r2 - part(T2, DWELL)) * math.exp(-(T3 - T2) / lag))
    s4 = tau >= T3
    r[s4] = r3 * np.exp(-(tau[s4] - T3) / lag)
    return r, r3


def analytic_events(start, amp):
    return Events(1, start - 0.5, start + math.asin(math.radians(5.0) / amp) / W, start + 0.5 * T,
                  (start + T1, start + T2), start + T3, amp)


@pytest.mark.parametrize("amp_deg, gain, lag", [(45.0, 0.35, 0.12), (90.0, 0.2, 0.3), (30.0, 0.5, 0.05)])
def test_peak_and_ratios_of_a_first_order_yaw_model(amp_deg, gain, lag):
    start, amp = 1.5, math.radians(amp_deg)
    t = grid()
    tau = t - start
    r, r_cos = first_order_yaw(tau, amp, gain, lag)
    ev = analytic_events(start, amp)
    # the true second peak: r' = 0, i.e. gain * u = r, in the last quarter (input rising from -amp)
    def rdot(x):
        rr, _ = first_order_yaw(np.array([x]), amp, gain, lag)
        return gain * swd_profile(np.array([x]), amp)[0] - rr[0]
    x_peak = brentq(rdot, T2 + 1e-9, T3 - 1e-9)
    peak = float(first_order_yaw(np.array([x_peak]), amp, gain, lag)[0][0])
    assert peak < 0
    # a sampled extremum lies within |r''| dt^2 / 8 of the true one
    curv = float(np.max(np.abs(np.diff(r, 2)))) / DT ** 2
    tol = curv * DT ** 2 / 8 + 1e-12
    assert M.peak_yaw_rate(t, r, ev) == pytest.approx(-peak, abs=tol)
    t_peak, _ = M.second_peak(t, r, ev)
    assert abs(t_peak - (start + x_peak)) <= DT / 2 + 1e-9
    for after in (1.0, 1.75):
        truth = r_cos * math.exp(-after / lag) / peak
        # the ratio's error: the peak's (relative) plus the linear interpolation of an exponential
        interp = abs(r_cos) * math.exp(-after / lag) / lag ** 2 * DT ** 2 / 8
        assert M.yaw_rate_ratio(t, r, ev, after) == pytest.approx(
            truth, abs=abs(truth) * tol / abs(peak) + interp / abs(peak) + 1e-12)
    assert M.yaw_rate_ratio(t, r, ev, 1.0) > 0  # a first-order lag decays without swinging back


def displacement_truth(amp, ga, tb, te):
    """Closed-form double integral of a_y = ga * u(tau) from tb (zero velocity and displacement)."""
    def seg1(x):
        v = ga * amp / W * (math.cos(W * tb) - math.cos(W * x))
        y = ga * amp / W * ((x - tb) * math.cos(W * tb) - (math.sin(W * x) - math.sin(W * tb)) / W)
        return v, y
    if te <= T1:
        return seg1(te)[1]
    v1, y1 = seg1(T1)
    h = te - T1
    assert te <= T2
    return y1 + v1 * h - ga * amp * h * h / 2


@pytest.mark.parametrize("amp_deg, ga, start", [(27.15, 0.2, 1.5), (45.0, 0.15, 1.437), (100.0, 0.08, 1.61)])
def test_lateral_displacement_is_the_closed_form_double_integral(amp_deg, ga, start):
    t = grid()
    amp = math.radians(amp_deg)
    ay = ga * swd_profile(t - start, amp) * 180 / math.pi  # ga m/s^2 per deg of steering
    ev = analytic_events(start, amp)
    gdeg = ga * 180 / math.pi
    truth = displacement_truth(amp, gdeg, ev.bos - start, ev.bos - start + 1.07)
    # trapezoid errors of both integrations over 1.07 s, the first node at BOS, the final interpolation
    a1, a2, amax = gdeg * amp * W, gdeg * amp * W ** 2, gdeg * amp
    tol = 1.07 * (1.07 * DT ** 2 / 12 * a2) + 1.07 * DT ** 2 / 12 * a1 + amax * DT ** 2 / 8 + 1.07 * a2 * DT ** 2 / 8
    got = M.lateral_displacement(t, ay, ev, 1.07)
    assert got == pytest.approx(truth, abs=tol)
    assert 1.07 > T1 - (ev.bos - start)  # BOS + 1.07 s lies in the dwell: both closed-form pieces used
    mirrored = Events(-1, ev.search_from, ev.bos, ev.reversal, ev.dwell, ev.cos, ev.amplitude)
    assert M.lateral_displacement(t, -ay, mirrored, 1.07) == pytest.approx(got, rel=1e-12)


def test_metrics_are_undefined_outside_the_record_and_without_a_peak():
    t = grid(3.5)
    ev = analytic_events(1.4, math.radians(45))
    r = np.zeros(t.size)
    assert math.isnan(M.peak_yaw_rate(t, r, ev)) and math.isnan(M.yaw_rate_ratio(t, r, ev, 1.0))
    r = -np.sin(np.linspace(0, 3, t.size))
    assert math.isnan(M.yaw_rate_ratio(t, r, ev, 1.75))  # COS + 1.75 s is past the record's end
    assert math.isnan(M.lateral_displacement(t[:200], r[:200], ev, 1.07))


# --- the whole chain: properties -----------------------------------------------------------------

def make_run(cols, name="run01"):
    signals = {"steering_wheel_angle": np.deg2rad(cols["SWA"]), "yaw_rate": np.deg2rad(cols["YawRate"]),
               "lateral_acceleration": np.asarray(cols["Ay"], float), "speed": cols["vx"] / 3.6}
    return Run(name, Path(f"{name}.csv"), cols["t"], signals)


def chain(run):
    prep = prepare(run, P, {**ANALYSIS}, ["yaw_rate", "lateral_acceleration"])
    vals = {m: M.METRICS[m].func(run.t, prep.experiment[M.SIGNAL_OF[m]], prep.events, ANALYSIS) for m in M.METRICS}
    return prep, vals


# a long lead-in: the filter's start transient (odd padding) has died out before the zeroing range
BASE = syn.run_columns(np.random.default_rng(7), 2.0 * syn.steady_A(), noise=False, lead_in=(3.0, 3.0), duration=9.0)


@settings(max_examples=12, deadline=None)
@given(shift=st.integers(0, 60))
def test_a_later_steer_shifts_the_events_and_leaves_the_metrics(shift):
    cols = {k: np.concatenate([np.full(shift, v[0]), v]) for k, v in BASE.items() if k != "t"}
    cols["t"] = np.round(np.arange(cols["SWA"].size) * DT, 10)
    p0, v0 = chain(make_run(BASE))
    p1, v1 = chain(make_run(cols))
    assert p1.events.bos - p0.events.bos == pytest.approx(shift * DT, abs=1e-9)
    assert p1.events.cos - p0.events.cos == pytest.approx(shift * DT, abs=1e-9)
    for m in v0:
        assert v1[m] == pytest.approx(v0[m], rel=1e-7, abs=1e-12), m


@settings(max_examples=12, deadline=None)
@given(k=st.floats(0.2, 5.0), mirror=st.booleans())
def test_scaled_responses_scale_the_peak_and_displacement_and_keep_the_ratios(k, mirror):
    s = -1.0 if mirror else 1.0
    cols = {**BASE, "SWA": s * BASE["SWA"], "YawRate": s * k * BASE["YawRate"], "Ay": s * k * BASE["Ay"]}
    _, v0 = chain(make_run(BASE))
    p1, v1 = chain(make_run(cols))
    assert p1.events.direction == (-1 if mirror else 1)
    assert v1["peak_yaw_rate"] == pytest.approx(k * v0["peak_yaw_rate"], rel=1e-9)
    assert v1["lateral_displacement"] == pytest.approx(k * v0["lateral_displacement"], rel=1e-9)
    for m in M.RATIOS:
        assert v1[m] == pytest.approx(v0[m], rel=1e-7, abs=1e-12)


# --- bad inputs: located messages ----------------------------------------------------------------

def problems(spec):
    from vdspec.spec import check_spec

    return [p for p in check_spec(spec) if p.severity == "error"]


LEFT_OUT = "; the analysis leaves this run out of every check and judges the other 9 of 10 runs"


def test_a_run_without_the_dwell_is_named_with_its_file(tmp_path):
    """The other nine runs remain: `vdspec check` warns (issue 12, item 6) and does not refuse the document."""
    from vdspec.spec import check_spec, load_spec

    spec = syn.write_project(tmp_path / "p")
    rng = np.random.default_rng(3)
    bad = tmp_path / "p" / "data" / "swd_a2_run09.csv"
    syn.write_csv(bad, syn.run_columns(rng, 2 * syn.steady_A(), dwell=0.0))
    (p,) = check_spec(spec)
    assert p.severity == "warning" and str(p.location) == str(bad) and p.hint
    assert p.message.startswith(f"maneuvers[0].runs: run swd_a2_run09 ({bad}): no dwell at the second steering "
                                "peak: ")
    assert "a sine with dwell holds it 0.5 s (S7.9.1)" in p.message and p.message.endswith(LEFT_OUT)
    assert bad in load_spec(spec).maneuvers[0].runs  # not refused


def test_a_run_too_short_after_cos_and_the_run_is_named(tmp_path):
    """The run is named by `vdspec check` (a warning) and left out by the analysis: every check is
    that of the nine other runs and names it."""
    from vdspec.results import validate
    from vdspec.spec import check_spec, load_spec

    spec_path = syn.write_project(tmp_path / "p")
    rng = np.random.default_rng(5)
    short = tmp_path / "p" / "data" / "swd_a2_run08.csv"
    syn.write_csv(short, syn.run_columns(rng, 2 * syn.steady_A(), duration=4.6))
    (p,) = check_spec(spec_path)
    assert p.severity == "warning" and str(p.location) == str(short)
    assert "swd_a2_run08" in p.message and "after the completion of steer" in p.message
    assert "COS + 1.75 s (S5.2.2)" in p.message and "record at least" in p.hint
    assert p.message.endswith(LEFT_OUT)
    m = validate(load_spec(spec_path), _serial())["maneuvers"][0]
    assert m["error"] is None
    left = next(r for r in m["runs"] if r["name"] == "swd_a2_run08")
    reason = left["left_out"]["yaw_rate"]
    assert left["left_out"] == {"yaw_rate": reason, "lateral_acceleration": reason}
    assert (left["events"], left["amplitude"], left["scalar"]) == (None, None, None)
    assert p.message == f"maneuvers[0].runs: run swd_a2_run08 ({short}): {reason}{LEFT_OUT}"
    assert all(r["left_out"] == {} and r["events"] is not None for r in m["runs"] if r is not left)
    # the same as the project without the run, which is named on every check
    without = validate(load_spec(syn.write_project(tmp_path / "q")), _serial())["maneuvers"][0]
    assert [(a["label"], sorted(a["runs"])) for a in m["amplitudes"]] == \
        [(a["label"], sorted(a["runs"])) for a in without["amplitudes"]]
    assert [len(a["runs"]) for a in m["amplitudes"]] == [3, 3, 3]
    assert m["validity"] == without["validity"]
    assert [c["node"] for c in m["checks"]] == [c["node"] for c in without["checks"]]
    for c, w in zip(m["checks"], without["checks"], strict=True):
        assert {k: v for k, v in c.items() if k != "warnings"} == {k: v for k, v in w.items() if k != "warnings"}
        (excluded,) = [x for x in c["warnings"] if x["code"] == "run-excluded"]
        assert [x for x in c["warnings"] if x is not excluded] == w["warnings"]
        assert excluded["message"] == (f"run swd_a2_run08 left out: {reason}; each amplitude's interval is "
                                       "from its runs among the other 9 of 10 runs")
    assert {c["verdict"] for c in m["checks"]} == {"PASS"}


def test_a_displacement_criterion_needs_the_lateral_acceleration_and_its_own_signal(tmp_path):
    chans = {"time": {"column": "t", "unit": "s"}, "steering_wheel_angle": {"column": "SWA", "unit": "deg"},
             "yaw_rate": {"column": "YawRate", "unit": "deg/s"}, "speed": {"column": "vx", "unit": "km/h"}}
    spec = syn.write_project(tmp_path / "p", channels=chans, criteria="""
        - {id: C-D, verifies: [REQ-2], metric: lateral_displacement, signals: [lateral_acceleration]}
        - {id: C-R, verifies: [REQ-1], metric: yaw_rate_ratio_1s, signals: [lateral_acceleration], allowance: 0.05}
    """)
    msgs = [p.message for p in problems(spec)]
    assert len(msgs) == 2
    assert msgs[0].startswith("maneuvers[0].channels: lateral_displacement integrates the lateral acceleration")
    assert msgs[1] == ("maneuvers[0].criteria[1].signals[0]: yaw_rate_ratio_1s is a metric of yaw_rate, "
                       "not of lateral_acceleration")


def test_a_missing_column_is_a_located_data_error(tmp_path):
    spec = syn.write_project(tmp_path / "p")
    f = tmp_path / "p" / "data" / "swd_a1.5_run01.csv"
    lines = f.read_text().splitlines()
    f.write_text("\n".join(",".join(x.split(",")[:3]) for x in lines) + "\n")  # t, SWA, YawRate only
    errs = problems(spec)
    assert errs and any("swd_a1.5_run01" in str(p) and "Ay" in str(p) for p in errs)


def test_A_must_be_declared(tmp_path):
    spec = syn.write_project(tmp_path / "p", analysis={"A": "0 deg"})
    (p,) = problems(spec)
    assert p.message.startswith("maneuvers[0].analysis.A: declare A") and "18.1 deg" in p.hint


def test_the_literal_zeroing_rule_fails_at_small_amplitudes_with_the_hint(tmp_path):
    """The bundled 1.5A runs: the 200 ms check rejects the opening exceedance (README (a))."""
    import shutil

    data = tmp_path / "p" / "data"
    data.mkdir(parents=True)
    for f in DATA.glob("swd_a1.5_run0[12].csv"):
        shutil.copy(f, data / f.name)
    spec = syn.write_project(tmp_path / "p", analysis={"A": "18.1 deg"})
    errs = problems(spec)
    assert len(errs) == 2 and all("not static pre-test data" in p.message and "rejected 1 earlier" in p.message
                                  and "zeroing.hold: 0 s" in p.hint for p in errs)
    assert "swd_a1.5_run01" in errs[0].message and "moves by 27.4 deg" in errs[0].message


# --- the pipeline on a synthetic project -----------------------------------------------------------

def _serial():
    from vdspec.execution import ExecutionSettings

    return ExecutionSettings.resolve(None, executor="serial", cache=False)


def test_the_right_model_passes_every_amplitude_and_a_wrong_one_fails(tmp_path):
    from vdspec.report import validate_results, write_html
    from vdspec.results import validate
    from vdspec.spec import load_spec

    spec = syn.write_project(tmp_path / "p")
    assert problems(spec) == []
    doc = validate(load_spec(spec), _serial())
    assert validate_results(doc) == []
    m = doc["maneuvers"][0]
    assert [a["label"] for a in m["amplitudes"]] == ["1.5A", "2A", "2.5A"]
    assert all(len(a["runs"]) == 3 for a in m["amplitudes"])
    assert {c["verdict"] for c in m["checks"]} == {"PASS"}, [c["message"] for c in m["checks"]]
    assert all(len(c["amplitudes"]) == 3 for c in m["checks"])
    assert m["validity"]["up_to"]["label"] == "2.5A" and m["validity"]["first_invalid"] is None
    assert m["validity"]["statement"].startswith("not invalid up to 2.5A")
    # the runs' per-run metrics and the regulation's verdicts (a linear car stops yawing: S5.2.1 passes)
    r = m["runs"][0]
    assert r["reference_time"] == r["events"]["bos"] and r["regulation"]["experiment"]["S5.2.1"] == "pass"
    assert r["regulation"]["experiment"]["S5.2.3"] == "n/a"  # below 5A
    html = tmp_path / "r.html"
    write_html(doc, html)
    text = html.read_text()
    assert ("Validity over the amplitude series" in text and "S5.2.1 limit 35 %" in text
            and "S5.2.3 limit 1.83 m" in text)

    wrong = {**syn.VEHICLE, "cf": syn.VEHICLE["cf"] * 0.8, "cr": syn.VEHICLE["cr"] * 1.2}  # more understeer
    spec = syn.write_project(tmp_path / "p", model_params=wrong)
    m = validate(load_spec(spec), _serial())["maneuvers"][0]
    verdicts = {c["criterion"]: c["verdict"] for c in m["checks"] if c["comparison"] == "average_of_metrics"}
    assert verdicts["C-PEAK"] == "FAIL" and verdicts["C-DISP"] == "FAIL"
    peak = next(c for c in m["checks"] if c["criterion"] == "C-PEAK" and c["comparison"] == "average_of_metrics")
    assert peak["amplitude"] == "1.5A" and peak["message"].startswith("at 1.5A")
    assert peak["experiment"] == peak["amplitudes"][0]["experiment"]
    assert m["validity"]["up_to"] is None and m["validity"]["first_invalid"]["label"] == "1.5A"


def test_from_scalar_leaves_lower_amplitudes_out_and_none_left_is_an_error(tmp_path):
    from vdspec.results import validate
    from vdspec.spec import load_spec

    spec = syn.write_project(tmp_path / "p", criteria="""
        - {id: C-D5, verifies: [REQ-2], metric: lateral_displacement, signals: [lateral_acceleration]}
        - {id: C-D2, verifies: [REQ-2], metric: lateral_displacement, signals: [lateral_acceleration],
           options: {from_scalar: 2}, allowance: 5 %}
        - {id: C-P, verifies: [REQ-1], metric: peak_yaw_rate, signals: [yaw_rate], allowance: 5 %}
    """)
    m = validate(load_spec(spec), _serial())["maneuvers"][0]
    by = {(c["criterion"], c["comparison"]): c for c in m["checks"]}
    d5 = by[("C-D5", "average_of_metrics")]
    assert d5["verdict"] == "ERROR" and "at or above 5A" in d5["message"] and "reach 2.5A" in d5["message"]
    assert [a["label"] for a in by[("C-D2", "average_of_metrics")]["amplitudes"]] == ["2A", "2.5A"]
    assert [a["label"] for a in by[("C-P", "metrics_of_average")]["amplitudes"]] == ["1.5A", "2A", "2.5A"]
    # C-D5 judges no amplitude: its ERROR is its own, no amplitude's; 1.5A has C-P's two checks, 2A four
    assert [lv["checks"] for lv in m["validity"]["amplitudes"]] == [2, 4, 4]
    assert m["validity"]["first_invalid"] is None and m["validity"]["up_to"]["label"] == "2.5A"


def test_validity_is_the_highest_amplitude_below_the_first_failure():
    from vdspec.maneuvers.sine_with_dwell.pipeline import Group

    groups = [Group(f"{s:g}A", s, s, math.radians(18.1 * s), 1, []) for s in (1.5, 2.0, 2.5, 3.0)]

    def check(node, verdicts):
        return {"node": node,
                "amplitudes": [{"label": g.label, "verdict": v} for g, v in zip(groups, verdicts, strict=True) if v]}

    v = validity(groups, [check("a", ["PASS", "PASS", "FAIL", "PASS"]), check("b", ["PASS", "PASS", "PASS", "PASS"])])
    assert v["up_to"]["label"] == "2A" and v["first_invalid"]["label"] == "2.5A"
    assert "invalid at 2.5A (45.2 deg) (a)" in v["statement"]
    v = validity(groups, [check("a", [None, "PASS", "PASS", "PASS"])])
    assert v["up_to"]["label"] == "3A" and v["amplitudes"][0]["verdict"] is None
    v = validity(groups, [check("a", ["ERROR", "PASS", "PASS", "PASS"])])
    assert v["up_to"] is None and v["statement"].startswith("no amplitude is passed: not evaluated at 1.5A")


# --- the bundled data: the generator's independent implementation and its README -------------------

def _generator():
    pytest.importorskip("vehiclemodels")
    name = "_vdspec_test_generate_sine_with_dwell"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / "generate_sine_with_dwell.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return sys.modules[name]


def _readme_rows():
    """file -> the README's numbers (table 'Runs'; 1.5A from table (b), the 200 ms check dropped)."""
    rows = {}
    for line in (DATA / "README.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not cells or not cells[0].startswith("swd_a") or len(cells) < 11:
            continue
        name, tag = cells[0].split(" ")[0], cells[0][len(cells[0].split(" ")[0]):].strip()
        if name.startswith("swd_a1.5") and tag != "(b)":
            continue
        rows[name] = {"bos": float(cells[4]), "cos": float(cells[5]), "peak": float(cells[7]),
                      "r1": float(cells[8]) / 100, "r175": float(cells[9]) / 100, "disp": float(cells[10])}
    return rows


def _bundled_preps():
    from vdspec.spec import load_spec

    spec = load_spec(ROOT / "requirements" / "compact_car.yaml")
    man = next(m for m in spec.maneuvers if m.type == "fmvss126-sine-with-dwell")
    from vdspec.maneuvers import load_analysed_runs

    runs = load_analysed_runs(man, man.analysis["sample_time"], signals=["yaw_rate", "lateral_acceleration"])
    p = Processing.of(man.analysis)
    return man.analysis, [(r, prepare(r, p, man.analysis, ["yaw_rate", "lateral_acceleration"])) for r in runs]


def test_the_bundled_runs_agree_with_the_generator_and_its_readme():
    gen = _generator()
    rows = _readme_rows()
    a, preps = _bundled_preps()
    assert len(preps) == 12 and set(rows) == {f"{r.name}.csv" for r, _ in preps}
    strict = 0
    for run, prep in preps:
        d = np.genfromtxt(run.path, delimiter=",", names=True)
        ref = gen.swd_metrics(d["t"], {k: d[k] for k in d.dtype.names}, hold_check=False)
        ev = prep.events
        got = {m: M.METRICS[m].func(run.t, prep.experiment[M.SIGNAL_OF[m]], ev, a) for m in M.METRICS}
        # the same definitions on the same samples: equal to rounding, where the generator's zeroing
        # range (a time comparison, t >= t75 - 1 s) holds the same 100 samples as vdspec's (indices)
        n_gen = int(np.sum((d["t"] >= ref["t75"] - 1.0) & (d["t"] < ref["t75"])))
        if n_gen == 100:
            assert ev.bos == pytest.approx(ref["bos"], abs=1e-9) and ev.cos == pytest.approx(ref["cos"], abs=1e-9)
            assert math.degrees(got["peak_yaw_rate"]) == pytest.approx(-ref["peak"], rel=1e-9)
            assert got["yaw_rate_ratio_1s"] == pytest.approx(ref["ratio_100"], abs=1e-9)
            assert got["yaw_rate_ratio_175s"] == pytest.approx(ref["ratio_175"], abs=1e-9)
            assert got["lateral_displacement"] == pytest.approx(ref["displacement"], abs=1e-9)
            strict += 1
        else:  # one more sample in its zeroing mean: offsets move by < ptp / 100, BOS by < 1e-4 s
            assert ev.bos == pytest.approx(ref["bos"], abs=1e-4) and ev.cos == pytest.approx(ref["cos"], abs=1e-4)
        # the README's rounded numbers: half a unit of their last digit, plus a margin for the files'
        # rounding of every sample (the README was computed before the CSV was written; 16.81 deg/s is
        # given for 16.8151 from the file)
        row = rows[f"{run.name}.csv"]
        assert ev.bos == pytest.approx(row["bos"], abs=6e-4) and ev.cos == pytest.approx(row["cos"], abs=6e-4)
        assert math.degrees(got["peak_yaw_rate"]) == pytest.approx(-row["peak"], abs=6e-3)
        assert got["yaw_rate_ratio_1s"] == pytest.approx(row["r1"], abs=6e-4)
        assert got["yaw_rate_ratio_175s"] == pytest.approx(row["r175"], abs=6e-4)
        assert got["lateral_displacement"] == pytest.approx(row["disp"], abs=6e-4)
    assert strict >= 6


def test_the_bundled_spec_checks_and_runs():
    from vdspec.report import validate_results
    from vdspec.results import validate
    from vdspec.spec import load_spec

    spec = ROOT / "requirements" / "compact_car.yaml"
    assert problems(spec) == []
    doc = validate(load_spec(spec), _serial())
    assert validate_results(doc) == [] and doc["summary"]["errors"] == 0
    m = next(m for m in doc["maneuvers"] if m["type"] == "fmvss126-sine-with-dwell")
    assert [a["label"] for a in m["amplitudes"]] == ["1.5A", "2A", "2.5A", "3A"]
    assert [a["scalar"] for a in m["amplitudes"]] == pytest.approx([1.5, 2.0, 2.5, 3.0], abs=0.02)


def test_a_wrong_A_is_an_error_not_a_merged_series(tmp_path):
    """A: 18 rad (a wrong unit) puts every run below 0.1A: one error naming A, no verdicts."""
    from dataclasses import replace

    from vdspec.results import analyse_maneuver
    from vdspec.spec import load_spec

    spec = load_spec(ROOT / "requirements" / "compact_car.yaml")
    man = next(m for m in spec.maneuvers if m.type == "fmvss126-sine-with-dwell")
    wrong = replace(man, analysis={**man.analysis, "A": 18.0})  # rad: 1031 deg
    part = analyse_maneuver(spec, wrong)
    assert part["error"] is not None and "A is probably wrong" in part["error"]
    assert "0.0263A-0.0526A of analysis.A = 1031 deg" in part["error"], part["error"]
    assert {c["verdict"] for c in part["checks"]} == {"ERROR"}
