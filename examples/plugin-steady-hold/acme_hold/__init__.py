"""A small, complete vdspec maneuver plug-in (docs/plugins.md): the steady steering hold.

Every run holds the steering wheel at a fixed angle between ``analysis.hold`` [start, end]
(seconds from the start of the record). Metric ``hold_gain``: the mean of the response over
the hold window divided by the mean steering-wheel angle over it, per run and on the signals
averaged over the runs; checked with vdspec's interval + allowance criteria.
"""

from __future__ import annotations

from pathlib import Path

from vdspec.plugins import ManeuverPlugin, Setting

HERE = Path(__file__).resolve().parent
STEERING = "steering_wheel_angle"


def hold_gain(t, u, y, hold) -> float:
    """Mean of ``y`` per mean of ``u`` over ``hold`` = (start, end) in s."""
    import numpy as np

    sel = (t >= hold[0]) & (t <= hold[1])
    return float(np.mean(y[sel]) / np.mean(u[sel])) if sel.any() else float("nan")


class SteadyHold(ManeuverPlugin):
    type = "acme-steady-hold"
    catalog_file = HERE / "acme-steady-hold.yaml"   # the catalog entry the plug-in brings
    docs = HERE / "README.md"
    settings = (
        Setting("sample_time", "common resampling grid"),
        Setting("hold", "the hold window [start, end] from the start of the record"),
    )

    def metrics(self):
        from vdspec.metrics import by_name, metric_def

        return by_name(metric_def("hold_gain", hold_gain, "gain", "Steady gain over the hold window",
                                  kind="hold"))

    def check_settings(self, ctx, path, analysis, channels, channels_path):
        start, end = analysis["hold"]
        if not 0.0 <= start < end:
            ctx.error(f"{path}.hold", f"the hold window [{start:g} s, {end:g} s] must be [start, end] "
                                      "with 0 <= start < end", "e.g. hold: [4 s, 8 s]")

    def analyse(self, spec, maneuver, simulator):
        import numpy as np

        from vdspec import criteria
        from vdspec.errors import AnalysisError
        from vdspec.maneuvers import check_head, json_num, load_analysed_runs, message_display, signal_doc

        analysis = maneuver.analysis
        hold = tuple(analysis["hold"])
        runs = load_analysed_runs(maneuver, analysis["sample_time"], prefetch=simulator.submit_run)
        for run in runs:
            if run.t[-1] < hold[1]:
                raise AnalysisError(f"run {run.name} ({run.path}) ends at {run.t[-1]:g} s, before the "
                                    f"end of the hold window ({hold[1]:g} s)",
                                    hint="record longer, or shorten analysis.hold")
        sims = simulator.simulate_runs(runs)            # trace-driven: the measured inputs
        signals = sorted({s for c in maneuver.criteria for s in c.signals})
        registry = self.metrics()
        # the averaged signals: every run on one grid from the start of its record
        n = min(r.t.size for r in runs)
        t = runs[0].t[:n] - runs[0].t[0]
        u_avg = np.mean([r.signals[STEERING][:n] for r in runs], axis=0)
        avg = {(src, s): np.mean([(r.signals if src == "experiment" else sim)[s][:n]
                                  for r, sim in zip(runs, sims, strict=True)], axis=0)
               for src in ("experiment", "simulation") for s in signals}
        per_run = [{src: {s: {} for s in signals} for src in ("experiment", "simulation")} for _ in runs]
        average = {src: {s: {} for s in signals} for src in ("experiment", "simulation")}
        checks = []
        for c in maneuver.criteria:
            for s in c.signals:
                values = {"runs": {"experiment": [], "simulation": []}, "average": {}}
                for i, (run, sim) in enumerate(zip(runs, sims, strict=True)):
                    for src, y in (("experiment", run.signals[s]), ("simulation", sim[s])):
                        v = hold_gain(run.t - run.t[0], run.signals[STEERING], y, hold)
                        values["runs"][src].append(v)
                        per_run[i][src][s][c.metric] = json_num(v)
                for src in ("experiment", "simulation"):
                    values["average"][src] = hold_gain(t, u_avg, avg[(src, s)], hold)
                    average[src][s][c.metric] = json_num(values["average"][src])
                for comparison in c.compare:
                    result = criteria.compare(comparison, values, c.allowance.get(comparison), c.metric,
                                              spec.project.confidence, message_display(c.metric, s, registry))
                    checks.append({**check_head(c, s, comparison, registry), **result.as_dict()})
        return {
            "runs": [{"name": r.name, "path": r.path, "reference_time": 0.0, "levels": {},
                      "metrics": per_run[i]} for i, r in enumerate(runs)],
            "average": average,
            "signals": {s: signal_doc(s) for s in [STEERING, *signals]},
            "series": {}, "mvw": {}, "checks": checks,
        }


plugin = SteadyHold()
