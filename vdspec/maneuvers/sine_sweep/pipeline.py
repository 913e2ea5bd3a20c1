"""ISO 7401 sine sweep (frequency response): the analysis pipeline of seed section 4.4.

For every run:

1. the effective span of the sweep from the steering's zero crossings (`effective_span`);
2. the measured steering (and speed) drive the model under test (trace-driven simulation);
3. measurement and simulation are cut alike (span plus `analysis.margin`), windowed alike
   (composite Hann fitted to the cut, or none) and zero-padded to one length, so all runs and
   their simulations share one frequency grid (`common_length`);
4. transfer functions from the steering-wheel angle to every analysed signal (FFT ratio, seed
   eq. 4.5, or H1) and the coherence of the measurement (eq. 4.4);
5. the usable band of every run: the coherent band (>= `analysis.coherence_threshold`)
   overlapping the declared `analysis.f_range`; the judged band of a signal is the
   intersection over runs.

Then the experimental transfer functions are averaged (real and imaginary parts, eq. 4.6-4.7)
with Student-t gain and phase intervals (eq. 4.8-4.9); the simulation is averaged alike.
Curve criteria (`gain`, `phase`, comparison `band`) judge the averaged simulation against the
interval plus allowance bin by bin over the judged band and report the validity limit (the
highest frequency up to which the simulation stays inside); characteristic values (steady-state
gain, peak frequency, ...) go through `vdspec.criteria` like the step's metrics.

Phases are in deg everywhere here (results included); angle allowances are converted to deg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from vdspec import criteria as crit
from vdspec.data import Run
from vdspec.errors import AnalysisError
from vdspec.maneuvers import (
    SOURCES,
    check_head,
    json_num,
    load_analysed_runs,
    metric_key,
    metric_values,
    run_failure,
    signal_doc,
)
from vdspec.metrics.frequency import validity_limit
from vdspec.signals.spectral import (
    average_transfer,
    coherence,
    common_length,
    cut_run,
    effective_span,
    gain_phase_intervals,
    h1_estimate,
    sweep_window,
    transfer_function,
    unwrapped_phase,
)
from vdspec.spec.model import Allowance, Criterion, Maneuver, Spec

if TYPE_CHECKING:  # pragma: no cover
    from vdspec.execution import Simulator

STEERING = "steering_wheel_angle"
CURVES = ("gain", "phase")


@dataclass(frozen=True)
class Cut:
    """One run cut to its effective span plus margins, with its simulation cut alike."""

    run: Run
    span: tuple[float, float]
    t: np.ndarray
    u: np.ndarray
    outputs: dict[str, np.ndarray]      # measured, per signal
    simulated: dict[str, np.ndarray]    # simulated, per signal


def cut(run: Run, sim: dict, signals: list[str], analysis: dict) -> Cut:
    """Steps 1 and 3 for one run: effective span and the cut of measurement and simulation."""
    t, u = run.t, run.signals[STEERING]
    try:
        span = effective_span(t, u, float(analysis["min_lobe"]))
        ys = [run.signals[s] for s in signals] + [np.asarray(sim[s], float) for s in signals]
        tc, (uc, *yc) = cut_run(t, span, u, *ys, margin=float(analysis["margin"]))
    except AnalysisError as exc:
        raise run_failure(run, exc) from None
    n = len(signals)
    return Cut(run, span, tc, uc, dict(zip(signals, yc[:n], strict=True)), dict(zip(signals, yc[n:], strict=True)))


def _window(analysis: dict, c: Cut):
    if analysis["window"]["type"] == "none":
        return None
    flank = float(analysis["window"]["flank"])
    return lambda t, u: sweep_window(t, c.span, flank=flank)


def _transfer(analysis: dict, c: Cut, y: np.ndarray, n_fft: int, nperseg: int):
    """(f, H, f_coh, coherence) of one run and signal; `nperseg` is the coherence's segment
    length, common to all runs so that their coherences share one grid."""
    try:
        if analysis["estimator"] == "h1":
            dt = float(c.t[1] - c.t[0])
            nperseg = max(int(round(float(analysis["h1"]["segment"]) / dt)), 8)
            nperseg = min(nperseg, c.t.size)
            f, H, C = h1_estimate(c.t, c.u, y, nperseg, float(analysis["h1"]["overlap"]))
            return f, H, f, C
        f, H = transfer_function(c.t, c.u, y, n_fft, _window(analysis, c))
        fc, C = coherence(c.t, c.u, y, nperseg)
        return f, H, fc, C
    except AnalysisError as exc:
        raise run_failure(c.run, exc) from None


def run_band(fc: np.ndarray, C: np.ndarray, threshold: float, f_range: tuple[float, float]) -> tuple[float, float]:
    """Usable band of one run: the coherent band overlapping the declared range, clipped to it.
    The coherence grid is coarser than the transfer function's; where the coherent band goes on
    past the first (last) coherence bin inside the range, the band reaches the range's edge."""
    from vdspec.signals.spectral import usable_band

    lo, hi = usable_band(fc, C, threshold, f_range)
    a, b = int(np.searchsorted(fc, lo)), int(np.searchsorted(fc, hi))
    if a > 0 and fc[a - 1] > 0 and C[a - 1] >= threshold:
        lo = f_range[0]
    if b + 1 < fc.size and C[b + 1] >= threshold:
        hi = f_range[1]
    return float(lo), float(hi)


def _deg(allowance: Allowance) -> Allowance:
    """An angle allowance (SI rad) in deg, the unit of the phases."""
    if allowance.kind == "percent":
        return allowance
    if allowance.kind == "any_of":
        return replace(allowance, parts=tuple(_deg(p) for p in allowance.parts))
    return replace(allowance, value=math.degrees(allowance.value))


def analyse(spec: Spec, maneuver: Maneuver, simulator: Simulator) -> dict:
    """Run the whole sine-sweep analysis of one maneuver; returns its results-document part."""
    analysis = dict(maneuver.analysis)
    from vdspec.maneuvers.sine_sweep import plugin

    registry = plugin.metrics()
    dt = float(analysis["sample_time"])
    f_range = tuple(float(v) for v in analysis["f_range"])
    threshold = float(analysis["coherence_threshold"])
    signals = sorted({s for c in maneuver.criteria for s in c.signals})
    runs = load_analysed_runs(maneuver, dt, signals, prefetch=simulator.submit_run)
    cuts = [cut(r, sim, signals, analysis) for r, sim in zip(runs, simulator.simulate_runs(runs), strict=True)]
    try:
        n_fft, _ = common_length([c.t for c in cuts])
    except AnalysisError as exc:
        raise AnalysisError(f"maneuver {maneuver.id} (runs {', '.join(r.name for r in runs)}): "
                            f"{exc.message}", hint=exc.hint) from None

    # MATLAB's default segmentation (8 segments at 50 % overlap) of the shortest cut run, for all
    nperseg = max(int(min(c.t.size for c in cuts) / 4.5), 8)
    f, H, coh, bands = spectra(cuts, signals, lambda c, y: _transfer(analysis, c, y, n_fft, nperseg),
                               threshold, f_range)
    return frequency_results(maneuver, spec.project.confidence, registry, cuts, signals, STEERING,
                             f, H, coh, bands, f_range, threshold,
                             run_extra=lambda cu: {"span": list(cu.span)})


def spectra(cuts, signals, transfer, threshold: float, f_range):
    """Per signal the transfer functions of every run (measured and simulated, rows of one
    array), the measured coherence and the run's usable band. `transfer(cut, y) -> (f, H, f_coh,
    C)` is the estimator (FFT ratio or H1), the same for measurement and simulation."""
    H: dict[tuple[str, str], np.ndarray] = {}
    coh: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    bands: dict[str, list[tuple[float, float]]] = {}
    f = None
    for s in signals:
        rows: dict[str, list[np.ndarray]] = {src: [] for src in SOURCES}
        cs: list[np.ndarray] = []
        for c in cuts:  # at least two (load_analysed_runs)
            f, He, fc, C = transfer(c, c.outputs[s])
            _, Hm, _, _ = transfer(c, c.simulated[s])
            rows["experiment"].append(He)
            rows["simulation"].append(Hm)
            cs.append(C)
        for src in SOURCES:
            H[(src, s)] = np.vstack(rows[src])
        C = np.vstack(cs)
        coh[s] = (fc, C)
        per_run = []
        for c, Ci in zip(cuts, C, strict=True):
            try:
                per_run.append(run_band(fc, Ci, threshold, f_range))
            except AnalysisError as exc:
                raise run_failure(c.run, exc, f"coherence of {s}: ") from None
        bands[s] = per_run
    return f, H, coh, bands


def frequency_results(maneuver: Maneuver, confidence: float, registry, cuts, signals,
                      input_signal: str, f, H, coh, bands, f_range, threshold,
                      run_extra=None) -> dict:
    """The shared second half of the frequency-response pipelines (sine sweep, random steer):
    judged bands, averaged curves with intervals, characteristic values (frequency metrics on
    the judged band; time-domain metrics, `kind == "time"`, per run on the whole cut record),
    curve and value checks with validity limits, and the results-document part."""
    judged = {}
    for s in signals:
        lo = max(b[0] for b in bands[s])
        hi = min(b[1] for b in bands[s])
        if not lo < hi:
            desc = ", ".join(f"{c.run.name} {b[0]:.3g}-{b[1]:.3g} Hz" for c, b in zip(cuts, bands[s], strict=True))
            raise AnalysisError(f"maneuver {maneuver.id}: the usable bands of {s} (coherence >= "
                                f"{threshold:g}) of the runs do not overlap: {desc}",
                                hint="check the runs with the narrowest band, or lower "
                                "analysis.coherence_threshold")
        judged[s] = (lo, hi)

    # curves on the declared range; phases unwrapped from its first bin
    sel = (f >= f_range[0] - 1e-9) & (f <= f_range[1] + 1e-9)
    fr = f[sel]
    curves: dict = {"f": fr, "f_range": list(f_range), "threshold": threshold}
    intervals = {}
    for s in signals:
        He, Hm = H[("experiment", s)][:, sel], H[("simulation", s)][:, sel]
        g, g_lo, g_hi, p, p_lo, p_hi = gain_phase_intervals(He, confidence)
        Hm_avg = average_transfer(Hm)
        pm = unwrapped_phase(Hm_avg)
        # the simulation's phase on the branch of the experiment's (both start at low f)
        k = int(np.flatnonzero(np.isfinite(p) & np.isfinite(pm))[0]) if np.any(np.isfinite(p) & np.isfinite(pm)) else 0
        pm = pm - 360.0 * np.round((pm[k] - p[k]) / 360.0) if np.isfinite(pm[k]) and np.isfinite(p[k]) else pm
        intervals[s] = {"gain": (g, g_lo, g_hi, np.abs(Hm_avg)), "phase": (p, p_lo, p_hi, pm)}
        fc, C = coh[s]
        csel = (fc > 0) & (fc <= 2.0 * f_range[1])
        curves[s] = {
            "experiment_gain_mean": g, "experiment_gain_lower": g_lo, "experiment_gain_upper": g_hi,
            "experiment_phase_mean": p, "experiment_phase_lower": p_lo, "experiment_phase_upper": p_hi,
            "simulation_gain": np.abs(Hm_avg), "simulation_phase": pm,
            "coherence": {"f": fc[csel], "min": np.nanmin(C[:, csel], axis=0)},
            "usable_band": list(judged[s]),
            "validity_limit": {"gain": None, "phase": None},
        }

    # characteristic values per run and of the averaged transfer functions, on the judged band
    used: dict[str, dict] = {}
    per_run = [metric_values(signals) for _ in cuts]
    average = metric_values(signals)
    values: dict[tuple[str, str], dict] = {}
    for c in maneuver.criteria:
        if c.metric in CURVES or c.metric not in registry:
            continue
        key = metric_key(c, used)
        func = registry[c.metric].func
        for s in c.signals:
            b = (f >= judged[s][0] - 1e-9) & (f <= judged[s][1] + 1e-9) & (f > 0)
            v: dict[str, list[float | None]] = {src: [] for src in SOURCES}
            avg = {}
            if registry[c.metric].kind == "time":
                # a time-domain metric of each run's whole record, output against the input;
                # averaged signals do not exist where the runs are not aligned (free driving)
                for src in SOURCES:
                    for i, cu in enumerate(cuts):
                        y = (cu.outputs if src == "experiment" else cu.simulated)[s]
                        val = _time_value(func, cu, y, c.options)
                        v[src].append(val)
                        per_run[i][src][s][key] = json_num(val)
                    avg[src] = float("nan")
                values[(c.id, s)] = {"runs": v, "average": avg}
                continue
            for src in SOURCES:
                for i, cu in enumerate(cuts):
                    val = _value(func, f[b], H[(src, s)][i, b], c.options, cu.run)
                    v[src].append(val)
                    per_run[i][src][s][key] = json_num(val)
                avg[src] = _value(func, f[b], average_transfer(H[(src, s)])[b], c.options, None)
                average[src][s][key] = json_num(avg[src])
            values[(c.id, s)] = {"runs": v, "average": avg}

    checks = []
    for c in maneuver.criteria:
        for s in c.signals:
            for comparison in c.compare:
                check = _check(c, s, comparison, values, registry, fr, intervals, judged, f_range,
                               confidence)
                checks.append(check)
                band = check.get("band")
                if band and curves[s]["validity_limit"][c.metric] is None:
                    curves[s]["validity_limit"][c.metric] = band["validity_limit"]

    return {
        "runs": [{
            "name": cu.run.name,
            "path": cu.run.path,
            **(run_extra(cu) if run_extra else {}),
            "usable_band": {s: list(bands[s][i]) for s in signals},
            "metrics": per_run[i],
        } for i, cu in enumerate(cuts)],
        "average": average,
        "signals": {s: signal_doc(s) for s in [input_signal, *signals]},
        "series": {},
        "curves": curves,
        "mvw": {},
        "checks": checks,
    }


def _time_value(func, cu: Cut, y, options) -> float:
    try:
        return float(func(cu.t, cu.u, y, **dict(options)))
    except AnalysisError as exc:
        raise run_failure(cu.run, exc) from None


def _value(func, f, H, options, run: Run | None) -> float:
    ok = np.isfinite(H)
    try:
        return float(func(f[ok], H[ok], **dict(options)))
    except AnalysisError as exc:
        if run is None:
            raise AnalysisError(f"averaged transfer function: {exc.message}", hint=exc.hint) from None
        raise run_failure(run, exc) from None


def _check(c: Criterion, signal: str, comparison: str, values, registry, f, intervals, judged,
           f_range, confidence) -> dict:
    head = check_head(c, signal, comparison, registry)
    allowance = c.allowance.get(comparison)
    if c.metric in CURVES:
        mean, lower, upper, sim = intervals[signal][c.metric]
        return {**head, **band_check(c.metric, f, mean, lower, upper, sim, allowance, judged[signal], f_range)}
    if allowance is not None and registry[c.metric].unit == "deg":
        allowance = _deg(allowance)
    if registry[c.metric].kind == "time" and comparison == "metrics_of_average":
        part = crit.error_comparison(
            f"{c.metric} has no metrics_of_average here: the runs are free driving, not aligned "
            "in time, so there is no averaged signal; use compare: [average_of_metrics]").as_dict()
        return {**head, **part, "band": None}
    result = crit.compare(comparison, values[(c.id, signal)], allowance, c.metric, confidence)
    return {**head, **result.as_dict(), "band": None}


def _interp(f: np.ndarray, y: np.ndarray, x: float) -> float:
    ok = np.isfinite(y)
    if not ok.any() or not f[ok][0] <= x <= f[ok][-1]:
        return float("nan")
    return float(np.interp(x, f[ok], y[ok]))


def band_check(quantity: str, f, mean, lower, upper, sim, allowance: Allowance | None,
               judged: tuple[float, float], f_range: tuple[float, float]) -> dict:
    """The curve check (seed 4.4.3): the averaged simulation's gain or phase (deg) inside the
    experimental interval +- allowance at every bin of the judged band (the declared range where
    every run is coherent). Returns the check's part of the results document."""
    unit = "deg" if quantity == "phase" else ""
    reference = None
    if allowance is None:
        width = 0.0
    elif quantity == "phase":
        width = _deg(allowance).width(0.0)
    elif allowance.kind == "percent":
        reference = allowance.at if allowance.at is not None else 1.0
        ref_gain = _interp(f, mean, reference)
        width = abs(ref_gain) * allowance.value if math.isfinite(ref_gain) else float("nan")
    else:
        width = allowance.width(0.0)
    allowance_doc = None if allowance is None else {"text": allowance.text, "width": width,
                                                   "reference_frequency": reference}
    sel = (f >= judged[0] - 1e-9) & (f <= judged[1] + 1e-9)
    if allowance is not None and not math.isfinite(width):  # a percent of a gain outside the data
        part = crit.error_comparison(
            f"the allowance {allowance.text} refers to the experimental gain at {reference:g} Hz, "
            f"outside the analysed range {f_range[0]:g}-{f_range[1]:g} Hz").as_dict()
        return {**part, "allowance": allowance_doc, "band": None}
    if not sel.any():
        part = crit.error_comparison(f"no frequency bin lies in the judged band "
                                      f"{judged[0]:.3g}-{judged[1]:.3g} Hz").as_dict()
        return {**part, "allowance": allowance_doc, "band": None}
    lo, hi = lower - width, upper + width
    limit = validity_limit(f[sel], sim[sel], lo[sel], hi[sel], (judged[0], judged[1]))
    fs, ss, ls, hs = f[sel], sim[sel], lo[sel], hi[sel]
    excess = np.where(np.isfinite(ss) & np.isfinite(ls) & np.isfinite(hs),
                      np.maximum(ls - ss, ss - hs), np.inf)
    outside = excess > 0
    n, n_out = int(sel.sum()), int(outside.sum())
    first_exit = float(fs[np.argmax(outside)]) if n_out else None
    truncated = (judged[0] > f_range[0] + 1e-9 or judged[1] < f_range[1] - 1e-9)
    scope = (f"judged {judged[0]:.3g}-{judged[1]:.3g} Hz of the declared {f_range[0]:g}-{f_range[1]:g} Hz "
             "(coherence below the threshold elsewhere)" if truncated else
             f"judged over the declared {f_range[0]:g}-{f_range[1]:g} Hz")
    if not math.isfinite(limit):
        limit_text = f"{quantity} invalid from the first judged bin ({fs[0]:.3g} Hz)"
    else:
        limit_text = f"{quantity} not invalid up to {limit:.3g} Hz"
    if n_out == 0:
        message = f"validity limit: {limit_text}; {scope}"
    else:
        message = (f"the averaged simulation's {quantity} leaves the experimental interval + allowance "
                   f"at {first_exit:.3g} Hz; validity limit: {limit_text}; {n_out} of {n} judged bins "
                   f"outside; {scope}")
    diff = ss - mean[sel]
    rms = float(np.sqrt(np.nanmean(diff ** 2))) if np.any(np.isfinite(diff)) else None
    ref = _interp(f, mean, 1.0)
    return {
        "experiment": {"value": ref, "lower": _interp(f, lower, 1.0), "upper": _interp(f, upper, 1.0),
                       "n": None, "std": None},
        "allowance": allowance_doc,
        "bounds": None,
        "simulation": {"value": _interp(f, sim, 1.0), "n": None},
        "error": {"absolute": rms,
                  "percent": (100.0 * rms / abs(ref) if rms is not None and ref and quantity == "gain"
                              else None)},
        "verdict": crit.PASS if n_out == 0 else crit.FAIL,
        "message": message,
        "edz": None,
        "band": {
            "quantity": quantity,
            "unit": unit or None,
            "f_range": list(f_range),
            "judged": [float(judged[0]), float(judged[1])],
            "allowance_width": width,
            "bins": n,
            "outside": n_out,
            "first_exit": first_exit,
            "max_excess": float(np.max(excess[np.isfinite(excess)])) if n_out and np.isfinite(excess).any() else 0.0,
            "validity_limit": limit if math.isfinite(limit) else None,
        },
    }
