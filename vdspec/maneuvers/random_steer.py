"""ISO 7401 random steering input (frequency response by H1), on the sine sweep's shared core.

For every run:

1. the measured input (`analysis.input`: the steering-wheel angle, or e.g. the road-wheel angle)
   and every other model input drive the model under test over the whole record (trace-driven);
2. per analysed signal, H1 = Pxy / Pxx of the measured and of the simulated output against the
   measured input (`h1_estimate`: Welch, Hann segments of `analysis.segment`, overlap
   `analysis.overlap`, the same segment length for every run so that all share one grid) and the
   measured coherence of the same segments;
3. the run's usable band: the coherent band (>= `analysis.coherence_threshold`) overlapping the
   declared `analysis.f_range`.

From there on the processing is the sine sweep's (`sine_sweep.frequency_results`): the judged
band of a signal is the intersection over runs, the experimental transfer functions are averaged
(eq. 4.6-4.7) with Student-t gain and phase intervals (eq. 4.8-4.9), the simulation is averaged
alike, curve criteria report validity limits, characteristic values go through
`vdspec.criteria`. Time-domain metrics (`time_lag`) are computed per run on the whole record.
The record is not cut: a random-steer run has no zero crossings to cut at.
"""

from __future__ import annotations

import numpy as np

from vdspec.data import load_runs
from vdspec.errors import AnalysisError
from vdspec.maneuvers.sine_sweep import Cut, _fail, _simulate, frequency_results, spectra
from vdspec.metrics import registry_for
from vdspec.models import ModelRunner
from vdspec.signals.spectral import h1_estimate
from vdspec.spec.model import Maneuver, Spec

TYPE = "iso7401-random-steer"


def analyse(spec: Spec, maneuver: Maneuver, model: ModelRunner) -> dict:
    """Run the whole random-steer analysis of one maneuver; returns its results-document part."""
    analysis = dict(maneuver.analysis)
    registry = registry_for(TYPE)
    dt = float(analysis["sample_time"])
    f_range = tuple(float(v) for v in analysis["f_range"])
    threshold = float(analysis["coherence_threshold"])
    source = str(analysis["input"])
    runs = load_runs(maneuver, dt)
    if len(runs) < 2:
        raise AnalysisError(f"maneuver {maneuver.id}: {len(runs)} run found, an interval needs at least 2",
                            hint="add runs or widen the runs: pattern")
    signals = sorted({s for c in maneuver.criteria for s in c.signals})
    for r in runs:
        missing = [s for s in [source, *signals] if s not in r.signals]
        if missing:
            raise AnalysisError(f"run {r.name} ({r.path}): no channel for {', '.join(missing)}",
                                hint="map the signal under the maneuver's channels:")
    cuts = []
    for r in runs:
        sim = _simulate(model, spec, r)
        cuts.append(Cut(r, (float(r.t[0]), float(r.t[-1])), r.t, r.signals[source],
                        {s: r.signals[s] for s in signals},
                        {s: np.asarray(sim[s], float) for s in signals}))
    nperseg = max(int(round(float(analysis["segment"]) / dt)), 8)
    short = [c.run.name for c in cuts if c.t.size < nperseg]
    if short:
        raise AnalysisError(
            f"maneuver {maneuver.id}: runs {', '.join(short)} are shorter than one H1 segment "
            f"({analysis['segment']:g} s)", hint="shorten analysis.segment")
    overlap = float(analysis["overlap"])

    def transfer(c: Cut, y):
        try:
            f, H, C = h1_estimate(c.t, c.u, y, nperseg, overlap)
        except AnalysisError as exc:
            raise _fail(c.run, exc) from None
        return f, H, f, C

    f, H, coh, bands = spectra(cuts, signals, transfer, threshold, f_range)
    return frequency_results(maneuver, spec.project.confidence, registry, cuts, signals, source,
                             f, H, coh, bands, f_range, threshold,
                             run_extra=lambda cu: {"span": list(cu.span)})
