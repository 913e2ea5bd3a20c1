"""Generate the bundled example's double-lane-change "measurements" (synthetic, reproducible).

    .venv/bin/python examples/generate_lane_change.py           # writes data/lane_change_60kph/

The manoeuvre follows the seed's section 4.5.2: the ISO 3888-1 double lane change (severe lane
change, 1999) at 60 km/h (+-2 km/h run to run), cruise control engaged, a driver steering through
the cone track "keeping the steering wheel movements as smooth as possible".  The lane change is
to the LEFT and back; the signals follow the test vehicle's SAE J670 axes (y to the right), so the
first steering-wheel extremum E1 is negative, B = E2 and C = E3 positive and E4 negative (the
seed's table 4.18 starts with a negative lateral acceleration).

The "real car" is the step-steer example's test vehicle (examples/test_vehicle.py: commonroad
multibody model, steering ratio, servo, cruise control), driven in closed loop
(``test_vehicle.simulate_closed_loop``, one driver sample every 10 ms).  This file adds

* the cone track (``Track``): section lengths and lane widths of ISO 3888-1 from the vehicle
  width of the parameter file, cone positions as data;
* the driver (``PreviewDriver``): a smooth desired line through the lanes (C2 quintic ramps in
  the transitions, a per-run lateral offset of the line in each lane), a two-level preview
  controller (anticipatory: the line's curvature read v*T_a ahead; compensatory: the lateral
  error predicted at the aim point v*T_p ahead, as a pure-pursuit curvature; both turned into a
  road-wheel angle with the understeer gradient), a transport delay, a first-order lag of the
  hands and a little band-limited hand jitter, gains and times varying run to run;
* the cone check (``cone_clearance``): the body rectangle (length l, width w of the parameter
  file, centred on the CG, turned by the yaw angle) must stay inside the lane bounds of sections
  1, 3, 5 and 6 and no cone may lie inside it; the generator raises ``ConeHit`` otherwise;
* the sensors of the step-steer generator (noise and per-run offsets, imported from
  examples/generate_step_steer.py, so the example files stay alike), and the CSV writer.

Every written run is checked with ``vdspec.maneuvers.lane_change.signals.lane_change_points`` (entry
steady state, four wave extrema, exit) on the measured steering-wheel angle.

Deterministic: run r draws from numpy.random.default_rng([seed, r]) (seed 3888 by default), so a
run does not depend on how many runs are generated, and running the generator twice gives
byte-identical files.  Requires the optional dependency group ``generate``.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.signal import butter, lfilter


def _load_example(name: str, filename: str):
    """An examples/ module by path under a private name (examples/ is not a package)."""
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, Path(__file__).resolve().with_name(filename))
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


# the other generators load test_vehicle.py under this same private name, so all share one module
tv = _load_example("_vdspec_example_test_vehicle", "test_vehicle.py")
step = _load_example("_vdspec_example_generate_step_steer", "generate_step_steer.py")

ROOT = Path(__file__).resolve().parents[1]
SEED = 3888  # ISO 3888-1, like 7401 (ISO 7401) for the step and 4401 for the sweep
N_RUNS = 8
DT = step.DT  # 0.01 s, 100 Hz; also the driver's sample period
COLUMNS = step.COLUMNS  # t, SWA, YawRate, Ay, vx -- the same files as data/step_70kph
NOISE = step.NOISE  # sensor white-noise std, the step generator's
OFFSET = step.OFFSET  # per-run sensor offset std, the step generator's
DURATION = 14.0  # s per file

# --- the track: ISO 3888-1:1999, severe lane change ---------------------------------------------
# (section, length m, lane width = factor * vehicle width + 0.25 m, or None for a transition)
ISO_SECTIONS = (
    (1, 15.0, 1.1),
    (2, 30.0, None),
    (3, 25.0, 1.2),
    (4, 25.0, None),
    (5, 15.0, 1.3),
    (6, 15.0, 1.3),
)
LANE_ADD = 0.25  # m
LATERAL_OFFSET = 3.5  # m, right cone line of section 1 to right cone line of section 3 (to the left)
CONES_PER_LINE = 3  # cones at the start, middle and end of each coned section, both sides


@dataclass(frozen=True)
class Lane:
    section: int
    x0: float  # m, start (entry gate) of the section, along the track
    x1: float  # m, end
    left: float  # m, y of the left cone line (SAE: y to the right, so left < right)
    right: float  # m, y of the right cone line

    @property
    def centre(self) -> float:
        return 0.5 * (self.left + self.right)

    @property
    def width(self) -> float:
        return self.right - self.left


@dataclass(frozen=True)
class Track:
    """Coned lanes of the double lane change, in the vehicle's SAE ground frame.

    x along the track from the entry gate (start of section 1) at x = 0; y to the right, the
    centre of the entry lane at y = 0.  Sections 1 and 5/6 share the right cone line; the right
    cone line of section 3 lies ``offset`` to the left of it.
    """

    lanes: tuple[Lane, ...]
    vehicle_width: float
    offset: float

    @property
    def length(self) -> float:
        return self.lanes[-1].x1

    def cones(self) -> np.ndarray:
        """(n, 2) cone positions (x, y), on the lane bounds; a shared position is listed once."""
        pts = []
        for ln in self.lanes:
            for x in np.linspace(ln.x0, ln.x1, CONES_PER_LINE):
                for y in (ln.left, ln.right):
                    p = (round(float(x), 6), round(float(y), 6))
                    if p not in pts:
                        pts.append(p)
        return np.array(pts)


def iso3888_track(vehicle_width: float, offset: float = LATERAL_OFFSET, width_scale: float = 1.0) -> Track:
    """The ISO 3888-1 track for a vehicle of the given width (m).

    ``width_scale`` multiplies every lane width (1 = the standard; < 1 for the tests that the cone
    check rejects a run); the lane-1 centre stays at y = 0 and the offset between the right cone
    lines stays ``offset``."""
    x = 0.0
    lanes = []
    w1 = (1.1 * vehicle_width + LANE_ADD) * width_scale
    right1 = 0.5 * w1
    for sec, length, factor in ISO_SECTIONS:
        if factor is not None:
            wl = (factor * vehicle_width + LANE_ADD) * width_scale
            right = right1 - offset if sec == 3 else right1
            lanes.append(Lane(sec, x, x + length, right - wl, right))
        x += length
    return Track(tuple(lanes), vehicle_width, offset)


# --- what varies run to run (uniform ranges) -----------------------------------------------------
SPEED_SET_KMH = (58.8, 61.2)  # cruise-control set speed: 60 km/h +- 2 with the sensor offset/noise
LEAD_IN_S = (2.3, 2.8)  # straight driving from the start of the file to the entry gate
# the driver's line: offset from the lane centre (m, + = right) in lanes 1, 3 and 5/6 ...
LINE_OFFSET_1 = (-0.05, 0.05)
LINE_OFFSET_3 = (-0.04, 0.04)
LINE_OFFSET_5 = (0.00, 0.10)  # a little right of the centre: less yaw at the entry
# ... and where the quintic ramps between them start and end (m along the track)
RAMP1 = ((12.0, 13.0), (42.0, 43.0))
RAMP2 = ((68.5, 69.5), (92.0, 93.0))
ANTICIPATION_S = (0.30, 0.36)  # T_a: the line's curvature is read v*T_a ahead ...
GAIN_A = (1.03, 1.10)  # ... with this gain (anticipatory, open-loop part)
PREVIEW_S = (0.9, 1.1)  # T_p: the compensatory aim point v*T_p ahead ...
GAIN_C = (0.8, 0.9)  # ... with this gain on the predicted lateral error ...
HEADING = (0.9, 1.1)  # ... and this weight H of its heading part (damping)
DELAY_S = (0.12, 0.18)  # reaction (transport) delay, rounded to the 10 ms driver period
HAND_LAG_S = (0.08, 0.12)  # first-order lag of the hands (neuromuscular)
JITTER_DEG = (0.15, 0.3)  # std of the hand jitter (deg hand wheel) ...
JITTER_BANDWIDTH_HZ = 2.0  # ... white noise through a 2nd-order Butterworth low-pass
JITTER_STRAIGHT = 0.25  # fraction of the jitter in the straight lead-in (full from 1 s before the gate)


def _quintic(s: float) -> float:
    """0 -> 1 over s in [0, 1], zero slope and curvature at both ends (C2)."""
    if s <= 0.0:
        return 0.0
    if s >= 1.0:
        return 1.0
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


@dataclass(frozen=True)
class DesiredLine:
    """The line the driver means to drive: y(x), constant in the lanes, quintic in the ramps."""

    y1: float
    y3: float
    y5: float
    ramp1: tuple[float, float]
    ramp2: tuple[float, float]

    def _piece(self, x: float) -> tuple[float, float, float, float]:
        a, b = self.ramp1
        c, d = self.ramp2
        if x < c:
            return self.y1, self.y3, a, b
        return self.y3, self.y5, c, d

    def __call__(self, x: float) -> float:
        ya, yb, a, b = self._piece(x)
        return ya + (yb - ya) * _quintic((x - a) / (b - a))

    def slope(self, x: float) -> float:
        """dy/dx."""
        ya, yb, a, b = self._piece(x)
        s = (x - a) / (b - a)
        return 0.0 if s <= 0.0 or s >= 1.0 else (yb - ya) / (b - a) * 30.0 * s * s * (1.0 - s) ** 2

    def curvature(self, x: float) -> float:
        """Signed curvature (1/m, + = turning right in SAE axes)."""
        ya, yb, a, b = self._piece(x)
        s = (x - a) / (b - a)
        if s <= 0.0 or s >= 1.0:
            return 0.0
        d1 = (yb - ya) / (b - a) * 30.0 * s * s * (1.0 - s) ** 2
        d2 = (yb - ya) / (b - a) ** 2 * 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s)
        return d2 / (1.0 + d1 * d1) ** 1.5


class PreviewDriver:
    """Closed-loop test driver (a callable for ``test_vehicle.simulate_closed_loop``).

    A two-level preview driver (anticipatory + compensatory, after Donges 1978).  Every 10 ms at
    t_k, from the car's position (X, Y), yaw angle psi and speed vx:
        kappa = kappa_d(X + vx * T_a)                          desired-line curvature, previewed
        L_p   = vx * T_p                                       preview distance
        e     = y_d(X) - Y + H L_p (y_d'(X) - tan psi)        lateral error predicted at the aim
                                                               point H L_p ahead (lateral + heading)
        delta = (G_a kappa + G_c 2 e / L_p^2) L (1 + K vx^2)   road-wheel angle: curvature ->
                                                               angle, understeer compensated
        c_k   = i_s * delta                                    intended hand-wheel angle
    The hands follow c_(k-d) + j_k (d: reaction delay in periods, j: band-limited jitter) through
    a first-order lag with time constant T_n (exact discretisation for a held input).
    """

    def __init__(self, line: DesiredLine, anticipation: float, preview: float, heading: float, gain_a: float,
                 gain_c: float, delay_steps: int, hand_lag: float, jitter: np.ndarray, wheelbase: float,
                 understeer: float, steering_ratio: float, t0: float, dt: float = DT):
        self.line = line
        self.anticipation = anticipation
        self.preview = preview
        self.heading = heading
        self.gain_a = gain_a
        self.gain_c = gain_c
        self.delay_steps = delay_steps
        self.alpha = math.exp(-dt / hand_lag)
        self.jitter = jitter
        self.wheelbase = wheelbase
        self.understeer = understeer
        self.ratio = steering_ratio
        self.t0 = t0
        self.dt = dt
        self.intended: list[float] = []
        self.initial = 0.0

    def aim(self, x: float, y: float, yaw: float, vx: float) -> float:
        line = self.line
        kappa = line.curvature(x + vx * self.anticipation)
        lp = vx * self.preview
        e = line(x) - y + self.heading * lp * (line.slope(x) - math.tan(yaw))
        curv = self.gain_a * kappa + self.gain_c * 2.0 * e / (lp * lp)
        return self.ratio * curv * self.wheelbase * (1.0 + self.understeer * vx * vx)

    def __call__(self, tk: float, z: np.ndarray, swa: float) -> float:
        k = int(round((tk - self.t0) / self.dt))
        self.intended.append(self.aim(float(z[tv.IX_X]), float(z[tv.IX_Y]), float(z[tv.IX_YAW]), float(z[tv.IX_VX])))
        i = k - self.delay_steps
        target = (self.intended[i] if i >= 0 else self.intended[0]) + self.jitter[k]
        return self.alpha * swa + (1.0 - self.alpha) * target


class ConeHit(RuntimeError):
    """A run left the lanes (the body crossed a cone line or touched a cone)."""


def body_corners(x: np.ndarray, y: np.ndarray, yaw: np.ndarray, length: float, width: float) -> np.ndarray:
    """(4, n, 2): the corners of the body rectangle (centred on the CG, SAE ground frame)."""
    out = []
    c, s = np.cos(yaw), np.sin(yaw)
    for dx in (0.5 * length, -0.5 * length):
        for dy in (-0.5 * width, 0.5 * width):
            out.append(np.stack([x + dx * c - dy * s, y + dx * s + dy * c], axis=-1))
    return np.array(out)


def cone_clearance(track: Track, x, y, yaw, length: float, width: float) -> dict:
    """Smallest clearance (m) of the body to the coned lanes; negative = a cone hit.

    Lane bounds: every body corner lying within a coned section's length must be inside its two
    cone lines (clearance: distance to the nearer line).  Cones: no cone may lie inside the body
    rectangle (clearance: distance of the cone to the rectangle).  Returns the minimum, and for
    each coned section (1, 3, 5, 6) its own minimum and the time index where it occurs.
    """
    x, y, yaw = (np.asarray(v, dtype=float) for v in (x, y, yaw))
    corners = body_corners(x, y, yaw, length, width)
    per = {}
    for ln in track.lanes:
        cx, cy = corners[..., 0], corners[..., 1]
        inside = (cx >= ln.x0) & (cx <= ln.x1)
        margin = np.where(inside, np.minimum(cy - ln.left, ln.right - cy), np.inf)
        m_t = margin.min(axis=0)
        per[ln.section] = (float(m_t.min()), int(np.argmin(m_t)))
    # cones against the rectangle: body-frame coordinates of every cone at every sample
    cones = track.cones()
    c, s = np.cos(yaw), np.sin(yaw)
    dxw = cones[:, 0][:, None] - x[None, :]
    dyw = cones[:, 1][:, None] - y[None, :]
    bx = dxw * c + dyw * s
    by = -dxw * s + dyw * c
    ox = np.abs(bx) - 0.5 * length
    oy = np.abs(by) - 0.5 * width
    outside = np.hypot(np.maximum(ox, 0.0), np.maximum(oy, 0.0))
    dist = np.where((ox < 0) & (oy < 0), np.maximum(ox, oy), outside)
    cone_min = float(dist.min())
    lane_min = min(v[0] for v in per.values())
    return {"min": min(lane_min, cone_min), "lanes": per, "cones": cone_min}


def draw_run(seed: int, run: int) -> tuple[dict, np.random.Generator]:
    """The drawn conditions of one run, and the generator positioned for the jitter and noise."""
    rng = np.random.default_rng([seed, run])
    u = rng.uniform
    cond = {
        "speed_kmh": u(*SPEED_SET_KMH),
        "lead_in": u(*LEAD_IN_S),
        "line_offset": (u(*LINE_OFFSET_1), u(*LINE_OFFSET_3), u(*LINE_OFFSET_5)),
        "ramp1": (u(*RAMP1[0]), u(*RAMP1[1])),
        "ramp2": (u(*RAMP2[0]), u(*RAMP2[1])),
        "anticipation": u(*ANTICIPATION_S),
        "gain_a": u(*GAIN_A),
        "preview": u(*PREVIEW_S),
        "gain_c": u(*GAIN_C),
        "heading": u(*HEADING),
        "delay": u(*DELAY_S),
        "hand_lag": u(*HAND_LAG_S),
        "jitter_deg": u(*JITTER_DEG),
        "offset": {k: rng.normal(0.0, s) for k, s in OFFSET.items()},
    }
    return cond, rng


def _fmt_clear(v: float) -> str:
    return f"{v:.3f}"


def simulate_run(vehicle, track: Track, cond: dict, rng: np.random.Generator, duration: float = DURATION,
                 preview_scale: float = 1.0) -> dict:
    """Drive one run; ``preview_scale`` scales the drawn preview time (tests only)."""
    c = vehicle.config
    p = vehicle.p
    st = tv.single_track_parameters(c)
    L = st["lf"] + st["lr"]
    K = st["m"] / L**2 * (st["lr"] / st["cf"] - st["lf"] / st["cr"])
    v = cond["speed_kmh"] / 3.6
    lanes = {ln.section: ln for ln in track.lanes}
    o1, o3, o5 = cond["line_offset"]
    line = DesiredLine(lanes[1].centre + o1, lanes[3].centre + o3, lanes[5].centre + o5, cond["ramp1"], cond["ramp2"])
    n_pre = int(round(c.settle_time / DT))
    n = int(round(duration / DT)) + 1
    # jitter: white noise through a 2nd-order Butterworth low-pass, scaled to the drawn std
    b, a = butter(2, JITTER_BANDWIDTH_HZ, fs=1.0 / DT)
    w = lfilter(b, a, rng.standard_normal(n_pre + n + 200))[200:]
    w *= math.radians(cond["jitter_deg"]) / w.std()
    tj = (np.arange(len(w)) - n_pre) * DT  # time of the jitter samples
    w *= JITTER_STRAIGHT + (1.0 - JITTER_STRAIGHT) * np.clip((tj - cond["lead_in"] + 1.0) / 1.0, 0.0, 1.0)
    driver = PreviewDriver(line, cond["anticipation"] * preview_scale, cond["preview"] * preview_scale,
                           cond["heading"], cond["gain_a"], cond["gain_c"], int(round(cond["delay"] / DT)),
                           cond["hand_lag"], w, L, K, c.steering_ratio, -n_pre * DT)
    x0 = -v * (cond["lead_in"] + n_pre * DT)  # at the entry gate (x = 0) at t = lead_in
    out = tv.simulate_closed_loop(vehicle, driver, v, duration, DT, x0=x0, y0=line.y1)
    t = out["time"]
    true = {
        "SWA": np.degrees(out["steering_wheel_angle"]),
        "YawRate": np.degrees(out["yaw_rate"]),
        "Ay": out["lateral_acceleration"],
        "vx": out["speed"] * 3.6,
    }
    meas = {k: true[k] + cond["offset"][k] + rng.normal(0.0, NOISE[k], n) for k in true}
    clear = cone_clearance(track, out["x"], out["y"], out["yaw"], p.l, p.w)
    return {"t": t, "true": true, "meas": meas, "out": out, "clearance": clear, "line": line, "driver": driver}


def analyse(t: np.ndarray, swa_deg: np.ndarray):
    """The project's lane-change points of a measured steering-wheel angle (deg)."""
    from vdspec.maneuvers.lane_change.signals import lane_change_points

    return lane_change_points(t, np.deg2rad(swa_deg))


def summarize(name: str, res: dict, cond: dict, points, track: Track) -> dict:
    t, meas, true, out = res["t"], res["meas"], res["true"], res["out"]
    x = out["x"]
    t_gate = float(np.interp(0.0, x, t))
    t_exit = float(np.interp(track.length, x, t))
    cl = res["clearance"]
    return {
        "run": name,
        "speed_set_kmh": cond["speed_kmh"],
        "speed_kmh": float(meas["vx"].mean()),
        "speed_min_kmh": float(true["vx"].min()),
        "speed_max_kmh": float(true["vx"].max()),
        "t_gate": t_gate,
        "t_end_track": t_exit,
        "anticipation": cond["anticipation"],
        "gain_a": cond["gain_a"],
        "preview": cond["preview"],
        "gain_c": cond["gain_c"],
        "heading": cond["heading"],
        "delay": int(round(cond["delay"] / DT)) * DT,
        "hand_lag": cond["hand_lag"],
        "line_offset": cond["line_offset"],
        "ay_peak": float(np.abs(meas["Ay"]).max()),
        "ay_peak_true": float(np.abs(true["Ay"]).max()),
        "yaw_rate_peak_dps": float(np.abs(true["YawRate"]).max()),
        "swa_peak_deg": float(np.abs(true["SWA"]).max()),
        "swa_rate_peak_dps": float(np.abs(np.diff(true["SWA"])).max() / DT),
        "beta_peak_deg": float(np.degrees(np.abs(out["side_slip_angle"]).max())),
        "clear_min": cl["min"],
        "clear_lanes": {s: v[0] for s, v in cl["lanes"].items()},
        "clear_cones": cl["cones"],
        "entry": (points.entry.t_start, points.entry.t_end, math.degrees(points.entry.level)),
        "extrema_t": points.extrema_t,
        "extrema_deg": tuple(math.degrees(v) for v in points.extrema_value),
        "middle_shape": points.middle_shape,
        "split": points.split,
        "t_exit": points.t_exit,
    }


def _track_table(track: Track) -> list[str]:
    lines = [
        "| section | x from m | x to m | length m | lane width m | left cone line y m | right cone line y m |",
        "|---|---|---|---|---|---|---|",
    ]
    coned = {ln.section: ln for ln in track.lanes}
    x = 0.0
    for sec, length, factor in ISO_SECTIONS:
        if sec in coned:
            ln = coned[sec]
            lines.append(f"| {sec} | {ln.x0:g} | {ln.x1:g} | {length:g} | {ln.width:.4f} ({factor:g} w + 0.25) |"
                         f" {ln.left:+.4f} | {ln.right:+.4f} |")
        else:
            lines.append(f"| {sec} | {x:g} | {x + length:g} | {length:g} | (transition, no cones) | | |")
        x += length
    return lines


def readme(seed: int, rows: list[dict], duration: float, track: Track, config, p) -> str:
    n = int(round(duration / DT)) + 1
    cones = track.cones()
    cone_txt = "; ".join(f"({cx:g}, {cy:+.4f})" for cx, cy in cones)
    lines = [
        "# data/lane_change_60kph -- synthetic double-lane-change measurements",
        "",
        "**These data are synthetic.** They stand in for the test-track runs of the seed's section 4.5.2",
        "(ISO 3888-1 double lane change at 60 km/h +- 2 km/h, cruise control engaged, the driver steering",
        "through the cone track as smoothly as possible; the seed chose 6 experiments).  Do not edit by",
        "hand; regenerate with",
        "",
        "```",
        f".venv/bin/python examples/generate_lane_change.py --seed {seed} --runs {len(rows)} --duration {duration:g}",
        "```",
        "",
        "(needs the optional dependency group `generate`: commonroad-vehicle-models; written with",
        f"version {step._vehiclemodels_version()}).  Deterministic: run *r* draws from",
        f"`numpy.random.default_rng([{seed}, r])`; two runs of the generator give byte-identical files.",
        "",
        "## Test vehicle",
        "",
        "The step-steer example's test vehicle: vehiclemodels multibody model (29 states), parameter set",
        f"{config.vehicle_id} (`parameters_vehicle1.yaml`, Ford Escort; length l = {p.l:g} m, width w = {p.w:g} m),",
        f"lateral tyre offsets p_hy1 = p_vy1 = 0, steering ratio {config.steering_ratio:g}:1, 8 Hz rate-limited",
        "steering servo, PI cruise control (`examples/test_vehicle.py`, `docs/example.md`).  Driven in closed",
        "loop by `test_vehicle.simulate_closed_loop`: the driver is sampled every 10 ms, the hand-wheel angle",
        "ramps linearly between samples, one `solve_ivp` call per period continues the state.  Signs:",
        "SAE J670 (x forward, y to the right, yaw clockwise), so the lane change to the left has y < 0 and",
        "a negative first steering-wheel extremum.",
        "",
        "## Track (ISO 3888-1:1999, severe lane change)",
        "",
        "Section lengths 15, 30, 25, 25, 15, 15 m; lane widths 1.1 w + 0.25 m (section 1), 1.2 w + 0.25 m",
        "(section 3), 1.3 w + 0.25 m (sections 5 and 6) with the vehicle width w of the parameter file;",
        f"lateral offset {track.offset:g} m to the left, taken between the right cone lines of sections 1 and",
        "3; sections 1, 5 and 6 share the right cone line.  These are the dimensions as recalled by the",
        "generator's author (the standard's text was not available to check them; the reading of the",
        "offset -- between the right cone lines -- is this generator's choice).  Ground frame: x from the",
        "entry gate, y to the right, y = 0 on the centre of the entry lane:",
        "",
        *_track_table(track),
        "",
        f"Cones (x m, y m), {CONES_PER_LINE} per cone line (start, middle, end of a coned section), treated as",
        f"points on the lane bounds: {cone_txt}.",
        "",
        "Cone check (the generator refuses a run that fails it): the body rectangle l x w, centred on the",
        "CG and turned by the yaw angle, at every 10 ms sample; every corner within a coned section's",
        "length must be inside both cone lines of that section, and no cone may lie inside the rectangle.",
        "Clearance = the smallest distance of a corner to a cone line, or of a cone to the rectangle.",
        "",
        "## Driver",
        "",
        "- Straight driving at the set speed (cruise control) from the start of the file to the entry",
        f"  gate, reached at t = U{LEAD_IN_S} s (lead-in); the track ends about 7.6 s later and the file",
        f"  runs on in the exit lane ({duration:g} s in all; see the end of this file).",
        "- Desired line y_d(x): constant in each lane at the lane centre plus a per-run offset",
        f"  (lane 1: U{LINE_OFFSET_1} m, lane 3: U{LINE_OFFSET_3} m, lanes 5/6: U{LINE_OFFSET_5} m; + = right),",
        f"  joined by C2 quintic ramps 10 s^3 - 15 s^4 + 6 s^5 from x = U{RAMP1[0]} to U{RAMP1[1]} m and from",
        f"  U{RAMP2[0]} to U{RAMP2[1]} m (the body reaches l/2 = {p.l / 2:.2f} m ahead of and behind the CG, so",
        "  the CG's line changes lanes within the transition sections shortened by that much at both",
        "  ends; the ramps start a little early because the driver anticipates).  The car starts on the",
        "  lane-1 line.",
        "- Two-level preview controller (anticipatory + compensatory, after Donges 1978), sampled every",
        "  10 ms, from the CG position (X, Y), yaw angle psi and speed vx:",
        "  `delta = (G_a kappa_d(X + vx T_a) + G_c 2 e / L_p^2) L (1 + K vx^2)`, road-wheel angle times the",
        "  steering ratio = intended hand-wheel angle.  kappa_d: curvature of the desired line read",
        "  vx T_a ahead (anticipation of the driver's and the car's lags); e = y_d(X) - Y + H L_p",
        "  (y_d'(X) - tan psi): the lateral error predicted at the aim point L_p = vx T_p ahead, its",
        "  heading part weighted by H; 2 e / L_p^2: the pure-pursuit curvature to that point; L, K:",
        "  wheelbase and understeer gradient of the single-track parameters derived from the same",
        "  parameter file (`test_vehicle.single_track_parameters`; G_a > 1 makes up for the multibody",
        "  car's about 6 % lower steady yaw gain).  Per run: T_a U" + f"{ANTICIPATION_S} s, G_a U{GAIN_A},",
        f"  T_p U{PREVIEW_S} s, G_c U{GAIN_C}, H U{HEADING}.",
        f"- Reaction delay U{DELAY_S} s, rounded to the 10 ms period; hands: first-order lag with time",
        f"  constant U{HAND_LAG_S} s; hand jitter: white noise through a 2nd-order Butterworth low-pass",
        f"  ({JITTER_BANDWIDTH_HZ:g} Hz), std U{JITTER_DEG} deg at the hand wheel, added to the delayed command",
        f"  ({JITTER_STRAIGHT:g} of it on the straight until 1 s before the entry gate, then ramped up over 1 s).",
        "- Sensors (the step-steer generator's model): white noise (std) SWA 0.1 deg, YawRate 0.1 deg/s,",
        "  Ay 0.05 m/s^2, vx 0.1 km/h; a constant offset per run and channel, normal with std 0.15 deg,",
        "  0.1 deg/s, 0.04 m/s^2, 0.1 km/h.",
        "",
        "## Files and columns",
        "",
        f"`run01.csv` ... `run{len(rows):02d}.csv`: one header line, comma separated, {n} samples at 100 Hz",
        f"({duration:g} s), t from 0 s.  Same columns, units and formats as data/step_70kph:",
        "",
        "| column | quantity | unit |",
        "|---|---|---|",
        "| t | time, uniform 0.01 s step from 0 | s |",
        "| SWA | steering-wheel (hand-wheel) angle | deg |",
        "| YawRate | yaw rate | deg/s |",
        "| Ay | lateral acceleration, sprung-mass CG, horizontal frame (roll-compensated) | m/s^2 |",
        "| vx | longitudinal speed (body x-velocity) | km/h |",
        "",
        "## Runs",
        "",
        "Entry gate: time the CG passes x = 0.  Peaks: largest magnitude of the noise-free signals (Ay of",
        "the measured file in brackets).  Clearance: smallest of the cone check over the run (sections",
        "1 / 3 / 5-6, cones).  E1..E4: `vdspec.maneuvers.lane_change.signals.lane_change_points` on the measured",
        "SWA (time s, value deg; the entry steady state is the mean over the steady interval).",
        "",
        "| run | set speed km/h | speed km/h (min-max true) | gate s | T_a s | G_a | T_p s | G_c | H | delay s | lag s"
        " | peak SWA deg | peak Ay m/s^2 | peak yaw rate deg/s | peak slip deg | min clearance m (1 / 3 / 5-6 / cones)"
        " | entry A deg | E1 | E2 = B | E3 = C | E4 | middle |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        cl = r["clear_lanes"]
        ex = " | ".join(f"{tt:.2f} s, {vv:+.1f}" for tt, vv in zip(r["extrema_t"], r["extrema_deg"], strict=True))
        lines.append(
            f"| {r['run']} | {r['speed_set_kmh']:.2f} | {r['speed_kmh']:.2f}"
            f" ({r['speed_min_kmh']:.1f}-{r['speed_max_kmh']:.1f})"
            f" | {r['t_gate']:.2f} | {r['anticipation']:.3f} | {r['gain_a']:.3f} | {r['preview']:.3f}"
            f" | {r['gain_c']:.3f}"
            f" | {r['heading']:.3f} | {r['delay']:.2f} | {r['hand_lag']:.3f}"
            f" | {r['swa_peak_deg']:.1f} | {r['ay_peak_true']:.2f} ({r['ay_peak']:.2f}) | {r['yaw_rate_peak_dps']:.1f}"
            f" | {r['beta_peak_deg']:.2f}"
            f" | **{r['clear_min']:.3f}** ({_fmt_clear(cl[1])} / {_fmt_clear(cl[3])} / {_fmt_clear(min(cl[5], cl[6]))}"
            f" / {_fmt_clear(r['clear_cones'])})"
            f" | {r['entry'][2]:+.2f} | {ex} | {r['middle_shape']} |"
        )
    ay = np.array([r["ay_peak_true"] for r in rows])
    sp = np.array([r["speed_kmh"] for r in rows])
    cmin = np.array([r["clear_min"] for r in rows])
    lines += [
        "",
        f"Mean speed {sp.min():.2f}-{sp.max():.2f} km/h; peak |Ay| {ay.min():.2f}-{ay.max():.2f} m/s^2; smallest",
        f"clearance {cmin.min():.3f} m (every run passes the cones).  The CG leaves the track"
        f" (x = {track.length:g} m) at",
        f"{min(r['t_end_track'] for r in rows):.2f}-{max(r['t_end_track'] for r in rows):.2f} s,"
        " so every file has at least"
        f" {duration - max(r['t_end_track'] for r in rows):.1f} s of driving on in the exit lane.",
    ]
    return "\n".join(lines) + "\n"


def generate(
    out_dir: Path,
    n_runs: int = N_RUNS,
    seed: int = SEED,
    duration: float = DURATION,
    runs: list[int] | None = None,
    write_readme: bool = True,
    track: Track | None = None,
    preview_scale: float = 1.0,
    verbose: bool = False,
) -> list[dict]:
    """Write run01.csv ... (and README.md) into out_dir; return the per-run summaries.

    ``runs`` selects run numbers (default 1..n_runs); a run's content depends only on seed, its
    number, duration and the track.  Raises ``ConeHit`` (before writing that run) if a run leaves
    the lanes, and vdspec's ``AnalysisError`` if the lane-change points cannot be found in it.
    ``track`` and ``preview_scale`` (default: the ISO track, the drawn preview) are for tests.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    config = tv.TestVehicleConfig()
    vehicle = tv.TestVehicle(config)
    p = vehicle.p
    track = track if track is not None else iso3888_track(p.w)
    rows = []
    for i in runs if runs is not None else range(1, n_runs + 1):
        t_run = time.perf_counter()
        cond, rng = draw_run(seed, i)
        res = simulate_run(vehicle, track, cond, rng, duration, preview_scale)
        name = f"run{i:02d}"
        cl = res["clearance"]
        if cl["min"] < 0.0:
            where = ", ".join(f"section {s}: {v[0]:+.3f} m at t = {res['t'][v[1]]:.2f} s"
                              for s, v in cl["lanes"].items())
            raise ConeHit(f"{name} hits a cone: smallest clearance {cl['min']:+.3f} m"
                          f" ({where}; cones {cl['cones']:+.3f} m)")
        points = analyse(res["t"], res["meas"]["SWA"])
        step.write_csv(out_dir / f"{name}.csv", res["t"], res["meas"])
        row = summarize(name, res, cond, points, track)
        row["seconds"] = time.perf_counter() - t_run
        rows.append(row)
        if verbose:
            ex = ", ".join(f"E{j + 1} {tt:.2f} s {vv:+.1f} deg"
                           for j, (tt, vv) in enumerate(zip(row["extrema_t"], row["extrema_deg"], strict=True)))
            c = row["clear_lanes"]
            print(
                f"{name}: speed {row['speed_kmh']:.2f} km/h (set {row['speed_set_kmh']:.2f},"
                f" true {row['speed_min_kmh']:.2f}-{row['speed_max_kmh']:.2f})"
                f"  gate {row['t_gate']:.2f} s  peak SWA {row['swa_peak_deg']:.1f} deg"
                f" (rate {row['swa_rate_peak_dps']:.0f} deg/s)  Ay {row['ay_peak_true']:.2f} m/s^2"
                f"  yaw rate {row['yaw_rate_peak_dps']:.1f} deg/s  slip {row['beta_peak_deg']:.2f} deg"
                f"  clearance {row['clear_min']:.3f} m (1: {c[1]:.3f}, 3: {c[3]:.3f}, 5: {c[5]:.3f}, 6: {c[6]:.3f},"
                f" cones {row['clear_cones']:.3f})\n    entry {row['entry'][0]:.2f}-{row['entry'][1]:.2f} s"
                f" A {row['entry'][2]:+.2f} deg; {ex}; middle {row['middle_shape']}, split {row['split']:.2f} s,"
                f" exit {row['t_exit']:.2f} s  [{row['seconds']:.1f} s]",
                flush=True,
            )
    if write_readme:
        (out_dir / "README.md").write_text(
            readme(seed, rows, duration, track, config, p), encoding="utf-8", newline="\n"
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "data" / "lane_change_60kph")
    ap.add_argument("--runs", type=int, default=N_RUNS)
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--duration", type=float, default=DURATION, help="file length, s")
    a = ap.parse_args(argv)
    t_start = time.perf_counter()
    rows = generate(a.out, a.runs, a.seed, a.duration, verbose=True)
    print(f"wrote {len(rows)} runs and README.md to {a.out} in {time.perf_counter() - t_start:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
