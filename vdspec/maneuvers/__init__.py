"""One analysis pipeline per implemented maneuver type of the catalog."""

from __future__ import annotations

from typing import Callable

from vdspec.errors import VdspecError


def pipeline_for(maneuver_type: str) -> Callable:
    """The analysis function `analyse(spec, maneuver, simulator) -> dict` of a maneuver type
    (``simulator``: a ``vdspec.execution.Simulator``)."""
    if maneuver_type == "iso7401-step":
        from vdspec.maneuvers.step_steer import analyse

        return analyse
    if maneuver_type == "iso7401-sine-sweep":
        from vdspec.maneuvers.sine_sweep import analyse

        return analyse
    if maneuver_type == "iso7401-random-steer":
        from vdspec.maneuvers.random_steer import analyse

        return analyse
    if maneuver_type == "iso3888-1-double-lane-change":
        from vdspec.maneuvers.lane_change import analyse

        return analyse
    raise VdspecError(f"maneuver type {maneuver_type!r} has no analysis pipeline yet",
                      hint=f"implemented types: {', '.join(IMPLEMENTED)}")


IMPLEMENTED = ("iso7401-step", "iso7401-sine-sweep", "iso7401-random-steer",
               "iso3888-1-double-lane-change")


def load_analysed_runs(maneuver, sample_time: float, signals=(), prefetch=None) -> list:
    """The maneuver's runs on their grids, with the checks every pipeline needs: at least two
    runs (an interval needs them) and every analysed signal mapped in each run.
    ``prefetch(run)`` (``Simulator.submit_run``) starts each run's simulation as soon as it is read."""
    from vdspec.data import load_runs
    from vdspec.errors import AnalysisError

    runs = load_runs(maneuver, sample_time, on_run=prefetch)
    if len(runs) < 2:
        raise AnalysisError(f"maneuver {maneuver.id}: {len(runs)} run found, an interval needs at least 2",
                            hint="add runs or widen the runs: pattern")
    for r in runs:
        missing = [s for s in signals if s not in r.signals]
        if missing:
            raise AnalysisError(f"run {r.name} ({r.path}): no channel for {', '.join(missing)}",
                                hint="map the signal under the maneuver's channels:")
    return runs
