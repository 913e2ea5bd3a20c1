"""Signal processing for the maneuver pipelines (seed 4.3.2): steady-state detection, step
levels, reference time and alignment. Pure numpy/scipy on plain arrays, SI units."""

from vdspec.signals.align import align, common_grid
from vdspec.signals.steady_state import steady_runs, steady_state_intervals, steady_state_mask
from vdspec.signals.step import (
    StepLevels,
    reference_time,
    steady_value_after,
    steady_value_before,
    step_levels,
)

__all__ = [
    "StepLevels",
    "align",
    "common_grid",
    "reference_time",
    "steady_runs",
    "steady_state_intervals",
    "steady_state_mask",
    "steady_value_after",
    "steady_value_before",
    "step_levels",
]
