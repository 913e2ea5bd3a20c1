"""ISO 7401 step steer: is the final value taken from a settled window (issue 12, item 1), and
what the peak metrics are for a response without overshoot (item 7).

Constructed cases with known answers:

* the settledness statistic (the drift between the halves of each test interval of the seed's
  sliding test, `settle.settledness`) of a sampled first-order lag is a geometric sum;
* a slow, overdamped second-order vehicle (slow pole 0.515 1/s, time constant 1.94 s, long
  against the default final-value window 1-4 s): its steady value from that window is about 30 %
  low, analytically (the mean of the exact ramp-step response over the window's samples);
* an overdamped second-order vehicle (damping ratio 1.5) has no overshoot: overshoot ratio
  exactly 1, peak value its steady value, no peak time; an underdamped one (0.55) overshoots by
  the analytic maximum of its ramp-step response.

Tolerances come from the sampling (interpolation and parabola bounds, as in test_step_metrics)
and from the noise put into the runs (the steering-wheel angle: 0.1 deg per sample).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

sys.path.insert(0, str(Path(__file__).parent))
import synthetic  # noqa: E402

from vdspec.maneuvers.step_steer import pipeline  # noqa: E402
from vdspec.maneuvers.step_steer.metrics import (  # noqa: E402
    aperiodic,
    overshoot_ratio,
    peak_time,
    peak_value,
)
from vdspec.maneuvers.step_steer.settle import settledness  # noqa: E402
from vdspec.results import validate  # noqa: E402
from vdspec.spec import check_spec, load_spec  # noqa: E402

DT = 0.01
SWA_NOISE = 0.1  # deg per sample, on the recorded steering-wheel angle
FAST = dict(synthetic.TRUE)  # K 0.3 1/s, wn 9 rad/s, zeta 0.55: settles in about 0.6 s
SLOW = {"K": 0.3, "wn": 3.0, "zeta": 3.0}  # overdamped, poles -0.515 and -17.5 1/s
OVERDAMPED = {"K": 0.3, "wn": 12.0, "zeta": 1.5}  # poles -4.58 and -31.4 1/s: no overshoot


# --------------------------------------------------------------------------- analytic responses


class Response:
    """Unit step response z(t) of K wn^2 / (s^2 + 2 zeta wn s + wn^2) / K and its integral,
    in closed form with the complex poles (underdamped), the double pole (critical damping) or
    the two real ones (overdamped)."""

    def __init__(self, wn: float, zeta: float):
        self.wn, self.zeta = wn, zeta
        if zeta < 1:
            self.beta = math.sqrt(1 - zeta**2)
            self.s = complex(-zeta * wn, wn * self.beta)
            self.phi = math.acos(zeta)
        elif zeta > 1:
            r = math.sqrt(zeta**2 - 1)
            self.p1, self.p2 = -wn * (zeta - r), -wn * (zeta + r)

    def z(self, t, n: int = 0):
        """n-th derivative of the step response (0 for t < 0; critical damping: n = 0 only)."""
        t = np.asarray(t, dtype=float)
        if self.zeta == 1:
            assert n == 0
            val = 1.0 - np.exp(-self.wn * t) * (1 + self.wn * t)
        elif self.zeta < 1:
            val = (1.0 if n == 0 else 0.0) - np.imag(self.s**n * np.exp(self.s * t + 1j * self.phi)) / self.beta
        else:
            p1, p2 = self.p1, self.p2
            val = (1.0 if n == 0 else 0.0) - (p2 * p1**n * np.exp(p1 * t) - p1 * p2**n * np.exp(p2 * t)) / (p2 - p1)
        return np.where(t >= 0, val, 0.0)

    def integral(self, t):
        """Z(t) = integral of z from 0 to t (0 for t < 0)."""
        t = np.asarray(t, dtype=float)
        if self.zeta == 1:
            w = self.wn
            val = t - 2 / w + np.exp(-w * t) * (2 / w + t)
        elif self.zeta < 1:
            e = (np.exp(self.s * t + 1j * self.phi) - np.exp(1j * self.phi)) / self.s
            val = t - np.imag(e) / self.beta
        else:
            p1, p2 = self.p1, self.p2
            val = t - (p2 * (np.exp(p1 * t) - 1) / p1 - p1 * (np.exp(p2 * t) - 1) / p2) / (p2 - p1)
        return np.where(t >= 0, val, 0.0)

    def ramp(self, t, ramp: float):
        """Response to a ramp from 0 to 1 in ``ramp`` s, t relative to the ramp's midpoint (the
        50 % point, the reference time): the step response averaged over the ramp."""
        t = np.asarray(t, dtype=float) + 0.5 * ramp
        return (self.integral(t) - self.integral(t - ramp)) / ramp


FINAL_WINDOW = np.round(np.arange(100, 401) * DT, 10)  # the grid of the default window 1-4 s


# --------------------------------------------------------------------------- synthetic projects


def write_runs(folder: Path, system: dict, n_runs: int = 5, seed: int = 11, duration: float = 8.0,
               yaw_noise: float = 0.0, ay_noise: float = 0.0) -> list[dict]:
    """Step-steer runs of ``system`` (as tests/synthetic.py: step at 2-2.5 s, 40 +- 3 deg in
    0.10-0.15 s, 70 +- 2 km/h, gain scattered by 2 % per run); the outputs are the exact
    responses to the clean steering plus the given noise (deg/s, m/s^2), the recorded steering
    has SWA_NOISE. Returns each run's ramp time and final angle (rad)."""
    rng = np.random.default_rng(seed)
    folder.mkdir(parents=True, exist_ok=True)
    t = np.round(np.arange(0.0, duration, DT), 10)
    drawn = []
    for i in range(n_runs):
        t_step = 2.0 + rng.uniform(0.0, 0.5)
        final = np.deg2rad(40.0 + rng.uniform(-3, 3))
        ramp = 0.1 + rng.uniform(0, 0.05)
        swa = final * np.clip((t - t_step) / ramp, 0.0, 1.0)
        vx = (70.0 + rng.uniform(-2, 2)) / 3.6
        r = synthetic.response(t, swa, **system) * (1 + rng.normal(0, 0.02))
        rows = np.column_stack([
            t,
            np.rad2deg(swa) + rng.normal(0, SWA_NOISE, t.size),
            np.rad2deg(r) + rng.normal(0, 1, t.size) * yaw_noise,
            vx * r + rng.normal(0, 1, t.size) * ay_noise,
            np.full(t.size, vx * 3.6),
        ])
        np.savetxt(folder / f"run{i + 1:02d}.csv", rows, delimiter=",", header="t,SWA,YawRate,Ay,vx",
                   comments="", fmt="%.6f")
        drawn.append({"ramp": ramp, "final": final})
    return drawn


def project(folder: Path, measured: dict, model: dict, criteria: str, analysis: str = "",
            **runs_kw) -> tuple[Path, list[dict]]:
    """A step-steer project: runs of the ``measured`` vehicle, the second-order model with the
    ``model`` parameters, the criteria (YAML list) and optional ``analysis:`` settings."""
    drawn = write_runs(folder / "runs", measured, **runs_kw)
    (folder / "model.py").write_text(synthetic.MODEL_PY)
    text = synthetic.spec_text(model, criteria=criteria)
    if analysis:
        text = text.replace("    runs: runs/run*.csv\n", f"    runs: runs/run*.csv\n    analysis: {analysis}\n")
    spec = folder / "spec.yaml"
    spec.write_text(text)
    return spec, drawn


def checks(spec: Path) -> dict[str, dict]:
    doc = validate(load_spec(spec))
    (m,) = doc["maneuvers"]
    assert m.get("error") is None, m.get("error")
    return {c["node"]: c for c in m["checks"]}


GAIN_RISE_EDZ = """\
    - id: C-GAIN
      verifies: [REQ-1]
      metric: steady_state_gain
      signals: [yaw_rate, lateral_acceleration]
      allowance: 5 %
    - id: C-RISE
      verifies: [REQ-2]
      metric: rise_time
      signals: [yaw_rate]
      allowance: {average_of_metrics: 0.05 s, metrics_of_average: 0.1 s}
    - id: C-EDZ
      verifies: [REQ-2]
      metric: edz
      signals: [yaw_rate]
      exclude: [-0.1 s, 0.8 s]
      allowance: 5 %
"""

PEAKS = """\
    - id: C-GAIN
      verifies: [REQ-1]
      metric: steady_state_gain
      signals: [yaw_rate]
      allowance: 5 %
    - id: C-OS
      verifies: [REQ-2]
      metric: overshoot_ratio
      signals: [yaw_rate, lateral_acceleration]
      allowance: {any_of: [10 %, 0.05]}
    - id: C-PV
      verifies: [REQ-2]
      metric: peak_value
      signals: [yaw_rate]
      allowance: 5 %
    - id: C-PT
      verifies: [REQ-2]
      metric: peak_time
      signals: [yaw_rate, lateral_acceleration]
      allowance: {average_of_metrics: 0.05 s, metrics_of_average: 0.1 s}
"""


def node(criterion: str, signal: str, comparison: str) -> str:
    return f"STEP::{criterion}::{signal}::{comparison}"


# --------------------------------------------------------------------------- the statistic


def test_drift_of_a_first_order_lag_is_the_geometric_sum():
    # z = 1 - exp(-t/tau) on the grid of the window 1-4 s; a test interval of 2 N1 samples
    # starting at a: the mean of exp(-t/tau) over N1 samples from a is
    # exp(-a/tau) (1 - q^N1) / (N1 (1 - q)), q = exp(-dt/tau)
    tau, n1 = 1.94, 50
    t = FINAL_WINDOW
    y = 0.02 + 0.3 * (1 - np.exp(-t / tau))
    q = math.exp(-DT / tau)

    def half(a):
        return math.exp(-a / tau) * (1 - q**n1) / (n1 * (1 - q))

    s = settledness(t, y, (1.0, 4.0), 0.3, window=1.0, increment=0.1, confidence=0.95, tolerance=0.02)
    # every test interval drifts (noise-free: each fails the t-test); the first drifts most
    expected = half(1.0) - half(1.0 + n1 * DT)
    assert s is not None and not s.settled
    assert s.drift == pytest.approx(expected, rel=1e-9)
    assert s.interval == pytest.approx((1.0, 1.99), abs=1e-12)
    assert s.span == pytest.approx((1.0, 4.0), abs=1e-12)
    # 21 regular starts (1.00, 1.10, ..., 3.00 s) and one flush with the end (3.01 s)
    starts = [1.0 + k * DT for k in (*range(0, 201, 10), 201)]
    assert s.tested == len(starts) == 22
    assert s.unsettled == sum(half(a) - half(a + n1 * DT) > 0.02 for a in starts)
    # a tolerance above the largest drift: settled; its worst interval is reported all the same
    calm = settledness(t, y, (1.0, 4.0), 0.3, 1.0, 0.1, 0.95, tolerance=1.01 * expected)
    assert calm is not None and calm.settled and calm.unsettled == 0
    assert calm.drift == pytest.approx(expected, rel=1e-9)
    # a step of the other sign: the same drift (a response moving on towards its steady value)
    mirrored = settledness(t, -y, (1.0, 4.0), -0.3, 1.0, 0.1, 0.95, 0.02)
    assert mirrored is not None and mirrored.drift == pytest.approx(expected, rel=1e-9)


def test_noise_alone_is_settled_and_no_response_is_not_tested():
    # white noise of 2 % of the step: a test interval that fails the t-test by chance drifts by
    # about 1.7 x 2 % / sqrt(50) = 0.5 % of the step, far below the 2 % tolerance
    t = FINAL_WINDOW
    for seed in range(20):
        y = 1.0 + np.random.default_rng(seed).normal(0, 0.02, t.size)
        s = settledness(t, y, (1.0, 4.0), 1.0, 1.0, 0.1, 0.95, 0.02)
        assert s is not None and s.settled, seed
        assert abs(s.drift) < 0.02
    assert settledness(t, np.ones_like(t), (1.0, 4.0), 0.0, 1.0, 0.1, 0.95, 0.02) is None


# --------------------------------------------------------------------------- item 1, end to end


def test_slow_system_with_the_default_window_is_an_error_naming_run_signal_window_and_setting(tmp_path):
    spec, _ = project(tmp_path / "slow", SLOW, SLOW, GAIN_RISE_EDZ, yaw_noise=0.1, ay_noise=0.03)
    c = checks(spec)
    for name in (node("C-GAIN", "yaw_rate", "average_of_metrics"), node("C-GAIN", "yaw_rate", "metrics_of_average"),
                 node("C-GAIN", "lateral_acceleration", "average_of_metrics"),
                 node("C-RISE", "yaw_rate", "average_of_metrics"), node("C-RISE", "yaw_rate", "metrics_of_average")):
        check = c[name]
        assert check["verdict"] == "ERROR", name
        message = check["message"]
        assert message.startswith("unsettled: the "), message
        assert "has not settled in its final-value window 1.00-4.00 s after the reference time" in message
        assert check["signal"] in message
        assert "analysis.steady_after (now 1 s)" in message and "analysis: {unsettled: warn}" in message
        if name.endswith("average_of_metrics"):
            assert "of run run0" in message  # the run with the largest drift is named
        else:
            assert "of run" not in message.split(";")[0] and "averaged" in message
    # the EDZ does not use the steady value: judged as before
    assert c[node("C-EDZ", "yaw_rate", "edz")]["verdict"] in ("PASS", "FAIL")


def test_warn_keeps_the_verdict_and_records_the_bias(tmp_path):
    spec, drawn = project(tmp_path / "slow", SLOW, SLOW, GAIN_RISE_EDZ, analysis="{unsettled: warn}",
                          yaw_noise=0.1, ay_noise=0.03)
    c = checks(spec)
    gain = c[node("C-GAIN", "yaw_rate", "average_of_metrics")]
    # the model is the vehicle: the same biased window in both, so the check passes ...
    assert gain["verdict"] == "PASS"
    unsettled = [w for w in gain["warnings"] if w["code"] == "unsettled"]
    assert len(unsettled) == 1 and "has not settled in its final-value window 1.00-4.00 s" in unsettled[0]["message"]
    # ... with the gain of the window's mean of the exact ramp response, about 30 % low
    slow = Response(SLOW["wn"], SLOW["zeta"])
    biased = np.mean([np.mean(slow.ramp(FINAL_WINDOW, d["ramp"])) for d in drawn])
    assert biased == pytest.approx(0.70, abs=0.02)
    # noise of the steering's levels: 0.1 deg over >= 100 samples, on >= 37 deg; 5 sigma
    tol = 5 * SWA_NOISE / math.sqrt(100) / 37.0
    assert gain["simulation"]["value"] == pytest.approx(SLOW["K"] * biased, rel=tol)
    for check in c.values():
        if check["metric"] == "edz":
            assert not [w for w in check["warnings"] if w["code"] == "unsettled"]
        else:
            assert check["verdict"] in ("PASS", "FAIL") and "unsettled" in {w["code"] for w in check["warnings"]}


def test_warn_keeps_a_fail(tmp_path):
    wrong = {**SLOW, "K": 1.2 * SLOW["K"]}
    spec, _ = project(tmp_path / "slow", SLOW, wrong, GAIN_RISE_EDZ, analysis="{unsettled: warn}", yaw_noise=0.1)
    gain = checks(spec)[node("C-GAIN", "yaw_rate", "average_of_metrics")]
    assert gain["verdict"] == "FAIL"
    assert [w["code"] for w in gain["warnings"] if w["code"] == "unsettled"] == ["unsettled"]


def test_a_later_window_on_a_longer_record_settles_and_gives_the_true_gain(tmp_path):
    # the setting the message names: the final value from 15 s on (exp(-15 s / 1.94 s) = 4e-4)
    spec, _ = project(tmp_path / "long", SLOW, SLOW, GAIN_RISE_EDZ, duration=40.0, yaw_noise=0.1,
                      ay_noise=0.03, analysis="{window: [-1 s, 30 s], steady_after: 15 s}")
    c = checks(spec)
    assert {check["verdict"] for check in c.values()} <= {"PASS", "FAIL"}
    assert not [w for check in c.values() for w in check["warnings"] if w["code"] == "unsettled"]
    gain = c[node("C-GAIN", "yaw_rate", "average_of_metrics")]
    assert gain["verdict"] == "PASS"
    # the remaining approach over 15-30 s: 1.06 x tau/15 s x exp(-15/tau) = 6e-5; steering noise
    tol = 1e-4 + 5 * SWA_NOISE / math.sqrt(100) / 37.0
    assert gain["simulation"]["value"] == pytest.approx(SLOW["K"], rel=tol)
    # the rise time of the slow pole, about tau ln 9 = 4.3 s (not the window's 1 s)
    rise = c[node("C-RISE", "yaw_rate", "average_of_metrics")]
    assert rise["simulation"]["value"] > 4.0


def test_a_slow_model_of_a_fast_car_names_the_simulation(tmp_path):
    spec, _ = project(tmp_path / "p", FAST, SLOW, GAIN_RISE_EDZ, yaw_noise=0.1, ay_noise=0.03)
    gain = checks(spec)[node("C-GAIN", "yaw_rate", "average_of_metrics")]
    assert gain["verdict"] == "ERROR"
    assert gain["message"].startswith("unsettled: the simulated yaw_rate of run run0")
    assert "measured yaw_rate" not in gain["message"]  # the measurement has settled


def test_fast_system_is_settled_and_the_setting_changes_nothing(tmp_path):
    strict, _ = project(tmp_path / "strict", FAST, FAST, GAIN_RISE_EDZ, yaw_noise=0.1, ay_noise=0.03)
    lenient, _ = project(tmp_path / "lenient", FAST, FAST, GAIN_RISE_EDZ, analysis="{unsettled: warn}",
                         yaw_noise=0.1, ay_noise=0.03)
    a, b = checks(strict), checks(lenient)
    assert a.keys() == b.keys()
    for name, check in a.items():
        assert check["verdict"] in ("PASS", "FAIL"), (name, check["message"])
        assert "unsettled" not in {w["code"] for w in check["warnings"]}, name
        assert (check["verdict"], check["simulation"], check["experiment"]) == (
            b[name]["verdict"], b[name]["simulation"], b[name]["experiment"]), name


def test_settings_are_checked(tmp_path):
    for analysis, where, what in (("{unsettled: maybe}", "analysis.unsettled", "error | warn"),
                                  ("{settle_tolerance: 100 %}", "analysis.settle_tolerance", "below 100 %")):
        folder = tmp_path / where.rsplit(".", 1)[1]
        spec, _ = project(folder, FAST, FAST, GAIN_RISE_EDZ, analysis=analysis, n_runs=2)
        problems = [str(p) for p in check_spec(spec)]
        assert len(problems) == 1 and where in problems[0] and what in problems[0], problems


# --------------------------------------------------------------------------- item 7: no overshoot


@pytest.mark.parametrize("zeta", [1.0, 1.5, 3.0])
@pytest.mark.parametrize("dt", [0.01, 0.001])
def test_an_aperiodic_response_has_ratio_one_its_steady_value_and_no_peak_time(zeta, dt):
    z = Response(9.0, zeta)
    t = np.arange(-0.5, 12.0, dt) + 0.37 * dt
    y0, gain = 0.02, -0.3  # a right turn
    y = y0 + gain * z.z(t)
    yss = y0 + gain
    assert aperiodic(t, y, y0, yss)
    assert overshoot_ratio(t, y, y0, yss) == 1.0
    assert peak_value(t, y, y0, yss) == yss
    assert math.isnan(peak_time(t, y, y0, yss))
    # a record that ends before the response comes to its steady value: nothing is observed
    early = t < 0.05
    assert math.isnan(overshoot_ratio(t[early], y[early], y0, yss))
    assert not aperiodic(t[early], y[early], y0, yss)


def test_an_overshoot_below_the_hysteresis_counts_as_none():
    # zeta 0.85: overshoot exp(-pi zeta / sqrt(1 - zeta^2)) = 0.63 % < the default 1 %
    z = Response(9.0, 0.85)
    t = np.arange(-0.5, 6.0, DT) + 0.37 * DT
    y = z.z(t)
    assert overshoot_ratio(t, y, 0.0, 1.0) == 1.0 and math.isnan(peak_time(t, y, 0.0, 1.0))
    expected = 1 + math.exp(-math.pi * 0.85 / math.sqrt(1 - 0.85**2))
    tp = math.pi / (9.0 * math.sqrt(1 - 0.85**2))
    m3 = abs(float(z.z(tp, 3)))
    assert overshoot_ratio(t, y, 0.0, 1.0, hysteresis=0.001) == pytest.approx(
        expected, abs=DT**3 * m3 / 16 * (1 + 9.0 * DT))
    assert not aperiodic(t, y, 0.0, 1.0, hysteresis=0.001)


def test_overdamped_measurement_and_simulation(tmp_path):
    spec, drawn = project(tmp_path / "od", OVERDAMPED, OVERDAMPED, PEAKS, yaw_noise=0.005, ay_noise=0.001)
    doc = validate(load_spec(spec))
    (m,) = doc["maneuvers"]
    c = {check["node"]: check for check in m["checks"]}
    for signal in ("yaw_rate", "lateral_acceleration"):
        for comparison in ("average_of_metrics", "metrics_of_average"):
            ratio = c[node("C-OS", signal, comparison)]
            assert ratio["verdict"] == "PASS"
            assert ratio["experiment"]["value"] == 1.0 and ratio["simulation"]["value"] == 1.0
            pt = c[node("C-PT", signal, comparison)]
            assert pt["verdict"] == pipeline.NOT_APPLICABLE == "N/A"
            assert pt["message"].startswith("not applicable: ") and signal in pt["message"]
            assert pt["warnings"] == [] and pt["margin"] is None
    for run in m["runs"]:
        for src in ("experiment", "simulation"):
            assert run["metrics"][src]["yaw_rate"]["overshoot_ratio"] == 1.0
            assert run["metrics"][src]["yaw_rate"]["peak_time"] is None
    # the peak value is the steady value: K times the step of the steering, less the approach
    # still left in the window 1-4 s (the mean of 1 - z over it, from the exact response)
    pv = c[node("C-PV", "yaw_rate", "average_of_metrics")]
    assert pv["verdict"] == "PASS"
    od = Response(OVERDAMPED["wn"], OVERDAMPED["zeta"])
    left = np.mean([1 - np.mean(od.ramp(FINAL_WINDOW, d["ramp"])) for d in drawn])
    step = np.mean([r["levels"]["final"] - r["levels"]["initial"] for r in m["runs"]])
    tol = 5 * SWA_NOISE / math.sqrt(100) / 37.0
    assert pv["simulation"]["value"] == pytest.approx(OVERDAMPED["K"] * step * (1 - left), rel=tol)
    assert {check["verdict"] for check in c.values()} <= {"PASS", pipeline.NOT_APPLICABLE}
    # N/A counts neither as PASS nor as ERROR: the summary, the roll-up, the report
    assert doc["summary"]["not_applicable"] == 4 and doc["summary"]["errors"] == 0
    pt_reqs = {r["id"]: r["status"] for r in doc["requirements"]}
    assert "ERROR" not in pt_reqs.values()
    from vdspec.report import render_html

    html = render_html(doc)
    assert 'class="badge v-na">N/A</span>' in html and "not applicable" in html


def test_overshooting_measurement_against_an_overdamped_model_fails(tmp_path):
    spec, drawn = project(tmp_path / "os", FAST, OVERDAMPED, PEAKS)
    c = checks(spec)
    # the measured overshoot: the maximum of the exact ramp response over its window mean
    z = Response(FAST["wn"], FAST["zeta"])
    tp = math.pi / (FAST["wn"] * z.beta)
    expected = []
    for d in drawn:
        best = minimize_scalar(lambda x, r=d["ramp"]: -float(z.ramp(x, r)), bounds=(tp - 0.2, tp + 0.2),
                               method="bounded", options={"xatol": 1e-10})
        expected.append(-best.fun / np.mean(z.ramp(FINAL_WINDOW, d["ramp"])))
    # sampling: alignment interpolates linearly (<= dt^2/8 |z''| per sample), the parabola's
    # vertex (dt^3 |z'''| / 16, next order O(wn dt)); the steering's noise moves the levels
    x = np.linspace(tp - 0.1, tp + 0.1, 201)
    m2, m3 = np.max(np.abs(z.z(x, 2))), np.max(np.abs(z.z(x, 3)))
    tol = 2 * DT**2 / 8 * m2 + DT**3 * m3 / 16 * (1 + FAST["wn"] * DT) + 5 * SWA_NOISE / math.sqrt(100) / 37.0
    for comparison in ("average_of_metrics", "metrics_of_average"):
        ratio = c[node("C-OS", "yaw_rate", comparison)]
        assert ratio["verdict"] == "FAIL", ratio["message"]
        assert ratio["simulation"]["value"] == 1.0
        assert ratio["simulation"]["value"] < ratio["bounds"]["lower"]
        assert c[node("C-PV", "yaw_rate", comparison)]["verdict"] == "FAIL"
        peak = c[node("C-PT", "yaw_rate", comparison)]
        assert peak["verdict"] == "FAIL", peak["message"]
    aom = c[node("C-OS", "yaw_rate", "average_of_metrics")]
    assert aom["experiment"]["value"] == pytest.approx(float(np.mean(expected)), abs=tol)
    assert "the simulation has no peak_time in 5 of the 5 runs" in c[node("C-PT", "yaw_rate",
                                                                          "average_of_metrics")]["message"]


def test_overdamped_measurement_against_an_overshooting_model_fails(tmp_path):
    spec, _ = project(tmp_path / "os", OVERDAMPED, FAST, PEAKS, yaw_noise=0.005, ay_noise=0.001)
    c = checks(spec)
    for comparison in ("average_of_metrics", "metrics_of_average"):
        peak = c[node("C-PT", "yaw_rate", comparison)]
        assert peak["verdict"] == "FAIL"
        assert "does not overshoot" in peak["message"] and "less damped than the vehicle" in peak["message"]
        assert peak["simulation"]["value"] == pytest.approx(math.pi / (FAST["wn"] * math.sqrt(1 - 0.55**2)),
                                                            abs=0.05)
        ratio = c[node("C-OS", "yaw_rate", comparison)]
        assert ratio["verdict"] == "FAIL" and ratio["experiment"]["value"] == 1.0


def test_spec_text_of_the_helper_is_valid(tmp_path):
    spec, _ = project(tmp_path / "p", FAST, FAST, PEAKS, analysis="{settle_tolerance: 3 %}",
                      n_runs=2)
    assert [str(p) for p in check_spec(spec)] == []
