"""ISO 4138 steady-state circular driving (vdspec/maneuvers/steady_state_circular): every metric
against the closed-form steady state of a linear single-track model with known cornering
stiffnesses, properties of the quasi-steady test and the cross plot, the pipeline end to end
with a Python model, bad inputs with located messages, and the bundled data against the
independent characteristic values of data/steady_state_circular/README.md."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
import synthetic_steady_state_circular as syn
from hypothesis import given, settings
from hypothesis import strategies as st

from vdspec.errors import AnalysisError
from vdspec.maneuvers.steady_state_circular import characteristics as ch
from vdspec.maneuvers.steady_state_circular import pipeline as pl
from vdspec.results import validate
from vdspec.spec import check_spec, load_spec

ROOT = Path(__file__).resolve().parents[1]
DEG = 180.0 / math.pi
ANALYSIS = {"sample_time": 0.04, "method": "constant-radius", "procedure": "discrete", "wheelbase": 2.6,
            "steering_ratio": 16.0, "radius": 100.0, "ackermann": "curvature", "zero_window": (0.0, 2.5),
            "ay_min": 0.2, "bin_width": 0.5, "point_duration": 2.0,
            "steady_state": {"window": 2.0, "increment": 0.1, "confidence": 0.95},
            "quasi_steady": {"max_ay_rate": 0.2, "max_speed_rate": 0.3, "hold_speed_rate": 0.05,
                             "hold_speed_tolerance": 0.5 / 3.6}}


def _run(cols: dict, name="run01"):
    from vdspec.data import Run

    t = np.asarray(cols["t"], float)
    signals = {"steering_wheel_angle": np.radians(cols["SWA"]), "yaw_rate": np.radians(cols["YawRate"]),
               "lateral_acceleration": np.asarray(cols["Ay"], float), "speed": np.asarray(cols["vx"]) / 3.6,
               "side_slip_angle": np.radians(cols["Beta"])}
    return Run(name=name, path=Path(f"runs/{name}.csv"), t=t, signals=signals)


def _points(cols, analysis=ANALYSIS) -> ch.Points:
    prep = pl.prepare_run(_run(cols), dict(analysis))
    return pl.run_points(prep, None, True)["experiment"]


def _veh(analysis=ANALYSIS, ackermann="curvature"):
    return ch.Vehicle(analysis["wheelbase"], analysis["steering_ratio"], analysis["radius"], ackermann)


# --------------------------------------------------------------------------------------------
# the metrics against the closed-form steady state (noise-free records, integrated transients)


@pytest.fixture(scope="module")
def radius_points():
    return _points(syn.constant_radius_run(None))


def test_the_discrete_points_are_the_test_speeds(radius_points):
    # 12 test speeds of 0.5 ... 6 m/s^2 on 100 m; every point a_y = v^2/R of its hold
    assert len(radius_points) == 12
    np.testing.assert_allclose(radius_points.ay, np.arange(0.5, 6.01, 0.5), rtol=2e-4)
    np.testing.assert_allclose(radius_points.ay, radius_points.v ** 2 / 100.0, rtol=2e-4)


def test_understeer_gradient_is_m_over_l_times_lr_over_cf_minus_lf_over_cr(radius_points):
    u = syn.understeer()
    # curvature r/v: exact in the steady state of the linear model; residual transient < 1e-4 rel.
    assert ch.understeer_gradient(radius_points, _veh(), (0.5, 3.0)) == pytest.approx(u, rel=1e-3)
    # the declared radius L/R (method 1): the same on a circle the car keeps to
    assert ch.understeer_gradient(radius_points, _veh(ackermann="radius"), (0.5, 6.0)) == pytest.approx(u, rel=1e-3)


def test_steering_wheel_angle_gradient_on_a_constant_radius_is_i_s_times_u(radius_points):
    assert ch.fit_slope(radius_points.ay, radius_points.swa, 0.5, 3.0) == pytest.approx(16.0 * syn.understeer(),
                                                                                        rel=1e-3)


def test_side_slip_gradient_on_a_constant_radius_is_minus_m_lf_over_l_cr(radius_points):
    assert ch.fit_slope(radius_points.ay, radius_points.beta, 0.5, 3.0) == pytest.approx(
        syn.side_slip_gradient(), rel=1e-3)


def test_yaw_rate_gain_and_characteristic_speed(radius_points):
    v = math.sqrt(3.0 * 100.0)  # a test speed: no interpolation between points
    assert ch.gain_at_speed(radius_points, radius_points.r, v) == pytest.approx(syn.yaw_gain(v), rel=1e-3)
    assert (ch.gain_at_speed(radius_points, radius_points.r, 40.0)
            != ch.gain_at_speed(radius_points, radius_points.r, 40.0))  # NaN outside
    u = ch.understeer_gradient(radius_points, _veh(), (0.5, 3.0))
    assert ch.characteristic_speed(u, 2.6) == pytest.approx(math.sqrt(2.6 / syn.understeer()), rel=1e-3)
    assert math.isnan(ch.critical_speed(u, 2.6))
    assert ch.critical_speed(-u, 2.6) == pytest.approx(math.sqrt(2.6 / syn.understeer()), rel=1e-3)
    assert ch.max_ay(radius_points) == pytest.approx(6.0, rel=2e-4)


def test_constant_steering_wheel_angle_gives_the_same_understeer_gradient():
    p = _points(syn.constant_steer_run(None), {**ANALYSIS, "method": "constant-steering-wheel-angle"})
    assert len(p) == 9
    assert np.ptp(p.swa) < 1e-9  # the wheel is held
    assert ch.understeer_gradient(p, _veh(), (0.5, 3.5)) == pytest.approx(syn.understeer(), rel=1e-3)
    # side slip: beta = lr rho - m lf a_y / (L cr), rho falling with a_y
    truth = (syn.VEHICLE["lr"] * ch.curvature(p)
             - syn.VEHICLE["m"] * syn.VEHICLE["lf"] * p.ay / (2.6 * syn.VEHICLE["cr"]))
    np.testing.assert_allclose(p.beta, truth, atol=2e-6)


@pytest.mark.parametrize("rate", [0.05, 0.1])
def test_a_slow_continuous_ramp_gives_the_understeer_gradient(rate):
    a = {**ANALYSIS, "procedure": "continuous"}
    p = _points(syn.ramp_run(None, rate), a)
    assert len(p) >= 8  # bins of 0.5 m/s^2 from 0.3 to 5 m/s^2
    # the lag a_dot tau (tau ~ 0.2 s) moves delta_U by ~U a_dot tau: a relative error below 1 %
    assert ch.understeer_gradient(p, _veh(), (0.5, 3.0)) == pytest.approx(syn.understeer(), rel=0.01)


# --------------------------------------------------------------------------------------------
# properties


@settings(max_examples=40, deadline=None)
@given(slope=st.floats(-5, 5), icpt=st.floats(-10, 10), lo=st.floats(0, 2), span=st.floats(1, 5))
def test_fit_slope_recovers_any_line(slope, icpt, lo, span):
    x = np.linspace(lo - 1, lo + span + 1, 25)
    assert ch.fit_slope(x, icpt + slope * x, lo, lo + span) == pytest.approx(slope, abs=1e-9 * (1 + abs(icpt)))


@settings(max_examples=25, deadline=None)
@given(cf=st.floats(4e4, 2e5), cr=st.floats(4e4, 2e5), lf=st.floats(0.8, 1.6), m=st.floats(800, 2500),
       radius=st.floats(30, 200))
def test_understeer_gradient_of_steady_points_for_any_vehicle(cf, cr, lf, m, radius):
    """Points straight from the closed-form steady state (constant radius): the metric is exact,
    under-, neutral- or oversteering."""
    p = {"m": m, "lf": lf, "lr": 2.7 - lf, "cf": cf, "cr": cr, "steering_ratio": 15.0, "Iz": 2000.0}
    u = syn.understeer(p)
    v = np.sqrt(np.linspace(0.5, 4.0, 8) * radius)
    ay = v * v / radius
    pts = ch.Points(ay=ay, swa=15.0 * (2.7 / radius + u * ay), v=v, r=v / radius)
    assert ch.understeer_gradient(pts, ch.Vehicle(2.7, 15.0, radius, "curvature"), (0.5, 4.0)) == \
        pytest.approx(u, abs=1e-12)


@settings(max_examples=25, deadline=None)
@given(scale=st.floats(0.01, 100), offset=st.floats(-50, 50), seed=st.integers(0, 10_000))
def test_the_steady_state_mask_does_not_depend_on_units_or_offsets(scale, offset, seed):
    """The t-test compares means with standard errors: a change of unit or zero leaves it as is."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 40.0, 0.04)
    y = np.where(t < 20, 1.0, 1.5) + rng.normal(0, 0.05, t.size)
    v = 10 + rng.normal(0, 0.02, t.size)
    m1, i1 = ch.quasi_steady_mask(t, {"lateral_acceleration": y, "speed": v}, "discrete", 2.0, 0.1, 0.95)
    m2, i2 = ch.quasi_steady_mask(t, {"lateral_acceleration": scale * y + offset, "speed": v}, "discrete",
                                  2.0, 0.1, 0.95)
    assert np.array_equal(m1, m2) and i1["runs"] == i2["runs"]
    assert m1.mean() > 0.8  # the noisy holds are steady
    starts, ok, w, _ = ch.test_intervals(t, {"lateral_acceleration": y}, 2.0, 0.1, 0.95, False)
    frac = (int(np.searchsorted(t, 20.0 - 1e-9)) - starts) / w
    assert not ok[(frac > 0.1) & (frac < 0.9)].any()  # the step (10 noise std) is never steady


@settings(max_examples=30, deadline=None)
@given(rate=st.floats(0.01, 1.0))
def test_a_straight_ramp_is_quasi_steady_exactly_below_the_declared_rate(rate):
    t = np.arange(0.0, 30.0, 0.04)
    ay = 0.5 + rate * t
    mask, _ = ch.quasi_steady_mask(t, {"lateral_acceleration": ay, "speed": 10 + 0.0 * t}, "continuous",
                                   2.0, 0.1, 0.95, max_ay_rate=0.2, max_speed_rate=0.3)
    assert mask.all() == (rate <= 0.2) and mask.any() == (rate <= 0.2)


def test_the_detrended_test_rejects_a_step_inside_a_ramp():
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 30.0, 0.04)
    ay = 0.5 + 0.1 * t + np.where(t > 15, 0.3, 0.0) + rng.normal(0, 0.02, t.size)
    mask, info = ch.quasi_steady_mask(t, {"lateral_acceleration": ay, "speed": 10 + 0 * t}, "continuous",
                                      2.0, 0.1, 0.95, 0.2, 0.3)
    assert mask.mean() > 0.6  # the noisy ramp on either side is quasi-steady
    starts, ok, w, _ = ch.test_intervals(t, {"lateral_acceleration": ay}, 2.0, 0.1, 0.95, True,
                                         {"lateral_acceleration": 0.2})
    k = int(np.searchsorted(t, 15.0, side="right"))
    frac = (k - starts) / w
    # every interval with the step (0.3 m/s^2, 15 noise std) inside its inner 80 % is rejected;
    # at the very edge a step is indistinguishable from the ramp's line (statistics, not a bug)
    assert not ok[(frac > 0.1) & (frac < 0.9)].any()


@settings(max_examples=30, deadline=None)
@given(shift=st.floats(-3, 3), allowance=st.floats(0.1, 2))
def test_cross_plot_points_shifted_by_less_than_the_allowance_are_inside(shift, allowance):
    xc = np.linspace(0.5, 6, 12)
    yc = 0.4 * xc + 0.02 * xc ** 2
    xm = np.linspace(0.6, 5.9, 30)
    ym = 0.4 * xm + 0.02 * xm ** 2 + shift
    j = ch.cross_plot_judgement(xc, yc, xm, ym, allowance, 0.0, 0.0, 0.0, extend=0.5)
    # linear interpolation of a parabola with 0.5 m/s^2 segments: at most 0.02 * 0.25^2 off
    if abs(shift) < allowance - 2e-3:
        assert j["inside"].all() and j["up_to"] == pytest.approx(xm[-1])
    elif abs(shift) > allowance + 2e-3:
        assert not j["inside"].any() and j["up_to"] is None


def test_cross_plot_validity_range_ends_below_the_first_point_outside():
    xc, yc = np.array([0.0, 2.0, 4.0, 6.0]), np.zeros(4)
    xm = np.array([0.5, 1.0, 3.0, 4.5, 5.0, 2.0])
    ym = np.array([0.0, 0.05, 0.05, 0.3, 0.0, -0.05])
    j = ch.cross_plot_judgement(xc, yc, xm, ym, 0.1, 0.0, 0.0, 0.0, extend=0.5)
    assert j["up_to"] == 3.0 and j["first_outside"] == 4.5 and int((~j["inside"]).sum()) == 1
    # the ISO 19364 ellipse: a horizontal tolerance widens the band by the slope times it
    j = ch.cross_plot_judgement(xc, 2 * xc, np.array([3.0, 3.5]), np.array([6.2, 7.25]), 0.1, 0.0, 0.1, 0.0, 0.5)
    assert list(j["inside"]) == [True, False] and j["half_width"][0] == pytest.approx(math.hypot(0.1, 0.2))
    # beyond the simulated curve (more than one bin): outside
    j = ch.cross_plot_judgement(xc, yc, np.array([7.0]), np.array([0.0]), 0.1, 0.0, 0.0, 0.0, 0.5)
    assert not j["inside"].any()


def test_the_common_curve_weighs_every_run_once():
    a = ch.Points(ay=np.array([0.5, 1.0, 1.02, 1.5]), swa=np.array([1.0, 2.0, 2.2, 3.0]), v=np.ones(4))
    b = ch.Points(ay=np.array([0.5, 1.0, 1.5, 2.0]), swa=np.array([1.0, 4.0, 3.0, 9.0]), v=np.ones(4))
    c = ch.common_curve([a, b], 0.5)
    np.testing.assert_allclose(c.ay, [0.5, (1.01 + 1.0) / 2, 1.5])  # 2.0: one run only, dropped
    np.testing.assert_allclose(c.swa, [1.0, (2.1 + 4.0) / 2, 3.0])


# --------------------------------------------------------------------------------------------
# the pipeline end to end


def _results(path: Path) -> dict:
    from vdspec.execution.simulator import ExecutionSettings

    return validate(load_spec(path), ExecutionSettings(executor="serial", cache=False))


def _checks(doc):
    return {c["node"].split("::", 1)[1]: c for m in doc["maneuvers"] for c in m["checks"]}


@pytest.fixture(scope="module")
def right_and_wrong(tmp_path_factory):
    base = tmp_path_factory.mktemp("ssc")
    right = _results(syn.project(base / "right"))
    wrong = _results(syn.project(base / "wrong", {**syn.VEHICLE, "cr": 0.7 * syn.VEHICLE["cr"]}))
    return right, wrong


def test_the_right_model_passes_every_check(right_and_wrong):
    right, _ = right_and_wrong
    checks = _checks(right)
    assert len(checks) == 7
    assert {c["verdict"] for c in checks.values()} == {"PASS"}, {k: c["message"] for k, c in checks.items()}
    m = right["maneuvers"][0]
    cv = m["characteristic_values"]["experiment"]["common"]
    # noise 0.05 deg on SWA, 0.05 deg/s on r: the common curve's U within 2 % of the truth
    assert cv["understeer_gradient"] == pytest.approx(syn.understeer(), rel=0.02)
    assert cv["side_slip_gradient"] == pytest.approx(syn.side_slip_gradient(), rel=0.02)  # the table still has it
    assert m["validity_range"]["up_to"] == pytest.approx(6.0, abs=0.05)
    from vdspec.report import validate_results

    assert validate_results(right) == []


def test_a_model_with_too_little_rear_stiffness_fails_and_says_up_to_where(right_and_wrong):
    _, wrong = right_and_wrong
    checks = _checks(wrong)
    for key in ("C-US::lateral_acceleration::average_of_metrics", "C-US::lateral_acceleration::metrics_of_average",
                "C-DU::lateral_acceleration::band"):
        assert checks[key]["verdict"] == "FAIL", key
    du = checks["C-DU::lateral_acceleration::band"]
    assert "measured points outside the band" in du["message"]
    # cr -30 %: U drops by m lf/(L cr) (1/0.7 - 1) = 2.3e-3 rad/(m/s^2), 0.05 deg at 0.4 m/s^2
    up = du["cross_plot"]["up_to"]
    assert up is None or up < 1.0
    assert wrong["maneuvers"][0]["validity_range"]["limited_by"] is not None


def test_the_report_section_draws_the_cross_plots(right_and_wrong, tmp_path):
    from vdspec.report import write_html

    _, wrong = right_and_wrong
    html = Path(write_html(wrong, tmp_path / "r.html")).read_text()
    assert "Conditional validity range" in html and "Characteristic values" in html
    assert html.count("ISO 19364 cross plot)") >= 2 and "outside the band" in html
    assert "understeer gradient U" in html


def test_left_turns_are_mirrored(tmp_path):
    def left(rng):
        cols = syn.constant_radius_run(rng)
        for k in ("SWA", "YawRate", "Ay", "Beta"):
            cols[k] = -cols[k]
        return cols

    doc = _results(syn.project(tmp_path, make=left))
    assert {c["verdict"] for c in _checks(doc).values()} == {"PASS"}
    assert doc["maneuvers"][0]["runs"][0]["direction"].startswith("negative")


# --------------------------------------------------------------------------------------------
# bad inputs: located messages


def _errors(path):
    return [p for p in check_spec(path) if p.severity == "error"]


def test_a_run_that_never_reaches_steady_state_is_named(tmp_path):
    """A continuous speed ramp analysed as discrete test speeds: after the first hold nothing is
    steady (the lateral acceleration rises 0.2 m/s^2 per 2 s window, ten noise std)."""
    spec = syn.project(tmp_path, make=lambda rng: syn.ramp_run(rng, 0.1), n=2)
    problems = _errors(spec)
    assert len(problems) == 2, [p.message for p in problems]  # both runs, before any simulation
    p = problems[0]
    assert "run01" in p.message and "run01.csv" in p.message and "quasi-steady point" in p.message
    assert "needs at least 3" in p.message and "procedure: continuous" in p.hint
    assert str(p.location.file).endswith("run01.csv")
    with pytest.raises(AnalysisError,
                       match=r"run run01 \(runs/run01\.csv\): (no quasi-steady stretch|[01] quasi-steady points?)"):
        pl.prepare_run(_run(syn.ramp_run(np.random.default_rng(0), 0.1, settle=0.0, ay_from=0.05)),
                       dict(ANALYSIS))


def test_a_ramp_too_fast_is_named_with_its_rate(tmp_path):
    with pytest.raises(AnalysisError) as exc:
        pl.prepare_run(_run(syn.ramp_run(np.random.default_rng(0), 1.0, ax_max=math.inf)),
                       {**ANALYSIS, "procedure": "continuous"})
    assert "run run01 (runs/run01.csv)" in exc.value.message and "ramp is too fast" in exc.value.message
    assert "faster than quasi_steady.max_ay_rate 0.2 m/s^3 (up to 1" in exc.value.message
    assert "slower" in exc.value.hint


def test_missing_channels_and_vehicle_data_are_located(tmp_path):
    spec = syn.project(tmp_path, n=2, make=syn.constant_steer_run, analysis=syn.ANALYSIS_STEER,
                       criteria=syn.CRITERIA + syn.PATH_CRITERIA)
    text = spec.read_text()
    spec.write_text(text.replace("      speed: {column: vx, unit: km/h}\n", "")
                    .replace("      wheelbase: 2.6 m\n", "")
                    .replace("      side_slip_angle: {column: Beta, unit: deg}\n", ""))
    msgs = [(p.message, p.location.line if p.location else None) for p in _errors(spec)]
    joined = "\n".join(m for m, _ in msgs)
    assert "no channel for 'speed'" in joined
    assert "wheelbase is not declared" in joined
    assert "needs the measured side slip angle" in joined
    assert all(line is not None for _, line in msgs)


def test_a_criterion_on_the_wrong_signal_and_a_frequency_allowance_are_refused(tmp_path):
    crit = """\
- {id: C-1, verifies: [REQ-1], metric: understeer_gradient, signals: [yaw_rate], allowance: 10 %}
- {id: C-2, verifies: [REQ-2], metric: understeer_angle_curve, signals: [lateral_acceleration], allowance: 5 % at 1 Hz}
"""
    spec = syn.project(tmp_path, criteria=crit, n=2)
    joined = "\n".join(p.message for p in _errors(spec))
    assert "taken of the simulated lateral_acceleration, not of yaw_rate" in joined
    assert "there is no frequency here" in joined


def test_a_run_missing_a_column_is_named(tmp_path):
    spec = syn.project(tmp_path, n=2)
    run = tmp_path / "runs" / "run02.csv"
    lines = run.read_text().splitlines()
    run.write_text("\n".join(",".join(c for i, c in enumerate(line.split(",")) if i != 4) for line in lines))
    joined = "\n".join(f"{p.location} {p.message}" for p in _errors(spec))
    assert "run02.csv" in joined and "vx" in joined


# --------------------------------------------------------------------------------------------
# the bundled data against the generator's independent characteristic values


def _readme_table():
    path = ROOT / "data" / "steady_state_circular" / "README.md"
    if not path.is_file():
        pytest.skip("data/steady_state_circular/README.md is not written yet")
    rows = {}
    for line in path.read_text().splitlines():
        m = re.match(r"\| (constant_radius|constant_steer) (run\d\d) \| (.*)", line)
        if m:
            cells = [c.strip() for c in m.group(3).split("|")]
            num = lambda c: float(c.split()[0]) if c and c[0] in "-0123456789" else math.nan  # noqa: E731
            rows[(m.group(1), m.group(2))] = {"swa_grad": num(cells[0]), "U": num(cells[2]),
                                              "beta_grad": num(cells[4]), "yaw_gain": num(cells[6])}
    return rows


def _se_slope(x, y, lo, hi):
    sel = (x >= lo) & (x <= hi)
    x, y = x[sel], y[sel]
    coef = np.polyfit(x, y, 1)
    res = y - np.polyval(coef, x)
    return math.sqrt(res @ res / (x.size - 2) / np.sum((x - x.mean()) ** 2))


@pytest.mark.parametrize("maneuver, folder", [("SSC-R100", "constant_radius"), ("SSC-SWA25", "constant_steer")])
def test_the_bundled_runs_match_the_generators_characteristic_values(maneuver, folder):
    from vdspec.data import load_runs

    table = _readme_table()
    spec = load_spec(ROOT / "requirements" / "compact_car.yaml")
    m = next(x for x in spec.maneuvers if x.id == maneuver)
    runs = load_runs(m, m.analysis["sample_time"])
    preps = pl.prepare_all(m, runs)
    veh = pl.vehicle(dict(m.analysis))
    for p in preps:
        ref = table[(folder, p.raw.name)]
        pts = pl.run_points(p, None, True)["experiment"]
        assert len(pts) == 17  # 17 test speeds: one point per hold
        du = ch.understeer_angle(pts, veh) * DEG
        u = ch.fit_slope(pts.ay, du, 0.4, 3.1)
        # the two implementations average different stretches of the same holds: agree within
        # three standard errors of the fitted slope (its scatter is the sensors' noise)
        se = _se_slope(pts.ay, du, 0.4, 3.1)
        assert se < 0.003
        assert u == pytest.approx(ref["U"], abs=3 * se), p.raw.name
        beta = pts.beta * DEG
        assert ch.fit_slope(pts.ay, beta, 0.4, 3.1) == pytest.approx(ref["beta_grad"],
                                                                     abs=3 * _se_slope(pts.ay, beta, 0.4, 3.1))
        if folder == "constant_radius":
            swa = pts.swa * DEG
            assert ch.fit_slope(pts.ay, swa, 0.4, 3.1) == pytest.approx(ref["swa_grad"],
                                                                        abs=3 * _se_slope(pts.ay, swa, 0.4, 3.1))
        # yaw-rate gain at 60 km/h: the noise of a 2 s mean of r (0.1 deg/s / sqrt(50)) is 0.2 % of
        # r there; interpolating between other points adds about as much
        assert ch.gain_at_speed(pts, pts.r, 60 / 3.6) == pytest.approx(ref["yaw_gain"], rel=0.006), p.raw.name


def test_the_bundled_spec_checks_and_runs(tmp_path):
    from vdspec.cli import main

    spec = ROOT / "requirements" / "compact_car.yaml"
    assert main(["check", str(spec)]) == 0
    status = main(["run", str(spec), "--json", str(tmp_path / "r.json"), "--html", str(tmp_path / "r.html"),
                   "--executor", "serial"])
    doc = json.loads((tmp_path / "r.json").read_text())
    assert status in (0, 1, 4) and doc["summary"]["errors"] == 0
    circular = [m for m in doc["maneuvers"] if m["type"] == "iso4138-steady-state-circular"]
    assert len(circular) == 2
    for m in circular:
        assert m["validity_range"]["up_to"] is not None


# --------------------------------------------------------------------------------------------
# review fixes: path metrics on a constant radius, one point per hold, the zero window, options


def test_path_metrics_and_the_radius_ackermann_angle_are_refused_on_a_constant_radius(tmp_path):
    """The trace-driven model leaves the measured circle: what depends on the path is refused,
    one located error each; with the wheel held (open loop) the same criteria are accepted."""
    spec = syn.project(tmp_path / "r", criteria=syn.CRITERIA + syn.PATH_CRITERIA, n=2,
                       analysis=syn.ANALYSIS + "  ackermann: radius\n")
    problems = _errors(spec)
    refused = [p for p in problems if "with method constant-radius" in p.message]
    assert (sorted(re.search(r"metric (\w+) with method", p.message).group(1) for p in refused)
            == sorted(pl.PATH_METRICS))
    for p in refused:
        assert "driven by the measured steering" in p.message and "not on the circle" in p.message
        assert "understeer_angle_curve" in p.hint and "constant-steering-wheel-angle" in p.hint
        assert p.location is not None and p.location.line is not None
    ack = [p for p in problems if "analysis.ackermann" in p.message]
    assert len(ack) == 1 and "not on the circle" in ack[0].message and "ackermann: curvature" in ack[0].hint
    assert len(problems) == len(pl.PATH_METRICS) + 1, [p.message for p in problems]
    spec = syn.project(tmp_path / "s", criteria=syn.CRITERIA + syn.PATH_CRITERIA, n=2,
                       make=syn.constant_steer_run, analysis=syn.ANALYSIS_STEER)
    assert _errors(spec) == []


def test_the_path_metrics_are_judged_with_the_wheel_held(tmp_path):
    doc = _results(syn.project(tmp_path, criteria=syn.CRITERIA + syn.PATH_CRITERIA, make=syn.constant_steer_run,
                               analysis=syn.ANALYSIS_STEER))
    checks = _checks(doc)
    assert len(checks) == 6 * 2 + 3
    assert {c["verdict"] for c in checks.values()} == {"PASS"}, {k: c["message"] for k, c in checks.items()}


def test_the_bundled_constant_radius_maneuver_has_no_path_metric():
    spec = load_spec(ROOT / "requirements" / "compact_car.yaml")
    m = next(x for x in spec.maneuvers if x.id == "SSC-R100")
    assert not {c.metric for c in m.criteria} & set(pl.PATH_METRICS)
    assert "REQ-14" in {r for c in m.criteria for r in c.verifies}


def _holds(t, v, t_from):
    """The data generator's rule, written again: |dv/dt| (2 s centred line) < 0.05 m/s^2 for
    at least 2 s from t_from on; the mean speed over the last 2 s of each segment."""
    dt = t[1] - t[0]
    n = int(round(2.0 / dt)) | 1
    j = np.arange(n) - (n - 1) / 2.0
    slope = np.full(v.size, np.inf)
    slope[(n - 1) // 2: v.size - (n - 1) // 2] = np.convolve(v, (j / (np.sum(j * j) * dt))[::-1], mode="valid")
    ok = np.concatenate(([False], (np.abs(slope) < 0.05) & (t >= t_from), [False]))
    d = np.flatnonzero(np.diff(ok.astype(int)))
    need = int(round(2.0 / dt))
    return [float(np.mean(v[b - need:b])) for a, b in zip(d[::2], d[1::2], strict=True) if b - a >= need]


def _readme_runs():
    text = (ROOT / "data" / "steady_state_circular" / "README.md").read_text()
    out = {}
    for folder, block in (("constant_radius", text.split("Method 1, constant radius")[1].split("Method 2")[0]),
                          ("constant_steer", text.split("Method 2, constant steering")[1].split("## ")[0])):
        for line in block.splitlines():
            m = re.match(r"\| (run\d\d) \| (.*)", line)
            if m:
                cells = [c.strip() for c in m.group(2).split("|")]
                k = 4 if folder == "constant_radius" else 5  # "test speeds" column
                first, last = (float(x) for x in cells[k + 1].split("/"))
                out[(folder, m.group(1))] = {"holds": int(cells[k]), "first": first, "last": last,
                                             "straight": float(cells[1]) + (0 if k == 4 else float(cells[2]))}
    return out


@pytest.mark.parametrize("maneuver, folder", [("SSC-R100", "constant_radius"), ("SSC-SWA25", "constant_steer")])
def test_every_bundled_run_gives_one_point_per_hold(maneuver, folder):
    from vdspec.data import load_runs

    table = _readme_runs()
    spec = load_spec(ROOT / "requirements" / "compact_car.yaml")
    m = next(x for x in spec.maneuvers if x.id == maneuver)
    preps = pl.prepare_all(m, load_runs(m, m.analysis["sample_time"]))
    for p in preps:
        ref = table[(folder, p.raw.name)]
        pts = pl.run_points(p, None, True)["experiment"]
        assert len(pts) == ref["holds"] == 17, (p.raw.name, pts.v * 3.6)
        holds = _holds(p.run.t - p.run.t[0], p.run.signals["speed"], ref["straight"] + 2.0)
        assert len(holds) == 17
        # at the holds' speeds (the same samples: the means agree to the noise, 0.1 km/h)
        np.testing.assert_allclose(pts.v * 3.6, np.array(holds) * 3.6, atol=0.2)
        assert np.all(np.diff(pts.v) > 0)  # one point per hold, in order
        # the first and the last hold's a_y (README: noise-free vx r; the files: 0.05 m/s^2 noise, offsets)
        assert pts.ay[0] == pytest.approx(ref["first"], abs=0.08) and pts.ay[-1] == pytest.approx(ref["last"], abs=0.1)
        assert ch.max_ay(pts) == pytest.approx(ref["last"], abs=0.1)


def test_steady_stretches_of_one_hold_give_one_point():
    t = np.arange(0.0, 40.0, 0.04)
    v = np.where(t < 20, 10.0, 12.0)
    ay = v * v / 100
    mask = np.ones(t.size, bool)
    mask[(t > 8) & (t < 8.2)] = False   # the t-test splits the first hold by chance
    mask[(t > 19) & (t < 22)] = False   # the speed change
    groups = ch.point_indices(t, ay, mask, "discrete", 2.0, 0.5, None, v, 0.5 / 3.6)
    assert len(groups) == 2 and t[groups[0][-1]] == pytest.approx(19.0)  # the later stretch of the hold
    assert len(ch.point_indices(t, ay, mask, "discrete", 2.0, 0.5, None)) == 3  # without the speeds


def test_a_zero_window_over_the_circle_entry_is_named(tmp_path):
    spec = syn.project(tmp_path, n=2, analysis=syn.ANALYSIS.replace("[0 s, 2.5 s]", "[0 s, 8 s]"))
    problems = _errors(spec)
    assert len(problems) == 2, [p.message for p in problems]
    p = problems[0]
    assert "run run01 (" in p.message and "run01.csv)" in p.message and "analysis.zero_window [0 s, 8 s]" in p.message
    assert "not straight driving" in p.message and "steering_wheel_angle by" in p.message
    assert "e.g. [0 s, 2.5 s]" in p.hint and str(p.location.file).endswith("run01.csv")
    with pytest.raises(AnalysisError, match="zero_window"):
        pl.prepare_run(_run(syn.constant_radius_run(np.random.default_rng(0))), {**ANALYSIS, "zero_window": (0.0, 8.0)})
    # the straight (noise only) passes
    pl.prepare_run(_run(syn.constant_radius_run(np.random.default_rng(0))), dict(ANALYSIS))


def test_options_beyond_the_driven_points_are_named(tmp_path, monkeypatch):
    crit = """\
- {id: C-GAIN, verifies: [REQ-1], metric: steady_state_gain, signals: [yaw_rate], options: {speed: 130 km/h}, \
allowance: 3 %}
- {id: C-US, verifies: [REQ-1], metric: understeer_gradient, signals: [lateral_acceleration], \
options: {range: [0.4 m/s^2, 1.2 m/s^2]}, allowance: 10 %}
- {id: C-DU, verifies: [REQ-2], metric: understeer_angle_curve, signals: [lateral_acceleration], allowance: 0.05 deg}
"""
    spec = syn.project(tmp_path, criteria=crit, n=2)
    problems = {re.search(r"criterion (C-\w+)", p.message).group(0): p for p in _errors(spec)}
    gain, us = problems["criterion C-GAIN"], problems["criterion C-US"]
    assert "options.speed 130 km/h" in gain.message and "km/h" in gain.message.split("lie at")[1]
    assert "inside the speeds driven" in gain.hint and gain.location.line is not None
    assert "options.range [0.4 m/s^2, 1.2 m/s^2]" in us.message and "needs at least 3" in us.message
    assert "a_y 0.499-6.01 m/s^2" in us.message and "widen options.range" in us.hint
    # analyse says the same in the checks (the other checks are evaluated): without vdspec check's
    import vdspec.maneuvers.steady_state_circular as pkg

    monkeypatch.setattr(type(pkg.plugin), "_check_options", lambda *args: None)
    doc = _results(spec)
    checks = _checks(doc)
    g = checks["C-GAIN::yaw_rate::average_of_metrics"]
    assert g["verdict"] == "ERROR" and "options.speed 130 km/h" in g["message"] and "hint:" in g["message"]
    assert checks["C-US::lateral_acceleration::metrics_of_average"]["verdict"] == "ERROR"
    assert checks["C-DU::lateral_acceleration::band"]["verdict"] == "PASS"


def test_clean_ups(monkeypatch, tmp_path):
    import dataclasses

    import vdspec.maneuvers.steady_state_circular as pkg

    assert "use_yaw_rate" not in {f.name for f in dataclasses.fields(ch.Vehicle)}
    assert not hasattr(ch, "METHODS") and not hasattr(ch, "ACKERMANN") and pkg.METHODS
    calls = []
    real = pl.zeroed
    monkeypatch.setattr(pl, "zeroed", lambda run, w, check=True: calls.append(check) or real(run, w, check))
    _results(syn.project(tmp_path, n=2))
    assert False in calls  # the simulation is zeroed by the same function (without the movement check)


def test_two_runs_get_the_iso19364_warning(tmp_path):
    """ISO 19364: at least three physical runs; two are analysed, with a warning at runs:."""
    import shutil

    from vdspec.spec import check_spec

    src = ROOT / "data" / "steady_state_circular" / "constant_steer"
    data = tmp_path / "data"
    data.mkdir()
    for name in ("run01.csv", "run02.csv"):
        shutil.copy(src / name, data / name)
    text = (ROOT / "requirements" / "compact_car.yaml").read_text()
    spec_path = tmp_path / "req" / "spec.yaml"
    spec_path.parent.mkdir()
    text = text.replace("../data/steady_state_circular/constant_steer/run*.csv", str(data / "run*.csv"))
    for rel in ("../build/", "../models/", "../data/"):
        text = text.replace(rel, str(ROOT / rel.strip("./")) + "/")
    spec_path.write_text(text)
    problems = check_spec(spec_path)
    warnings = [p for p in problems if p.severity == "warning" and "ISO 19364 asks for at least three" in p.message]
    assert len(warnings) == 1 and "SSC-SWA25" in warnings[0].message
    assert warnings[0].location.file == str(spec_path) and warnings[0].location.line
    assert not [p for p in problems if p.severity == "error"]
