"""One analysis pipeline per implemented maneuver type of the catalog."""

from __future__ import annotations

from typing import Callable

from vdspec.errors import VdspecError


def pipeline_for(maneuver_type: str) -> Callable:
    """The analysis function `analyse(spec, maneuver, model) -> dict` of a maneuver type."""
    if maneuver_type == "iso7401-step":
        from vdspec.maneuvers.step_steer import analyse

        return analyse
    if maneuver_type == "iso7401-sine-sweep":
        from vdspec.maneuvers.sine_sweep import analyse

        return analyse
    if maneuver_type == "iso7401-random-steer":
        from vdspec.maneuvers.random_steer import analyse

        return analyse
    raise VdspecError(f"maneuver type {maneuver_type!r} has no analysis pipeline yet",
                      hint=f"implemented types: {', '.join(IMPLEMENTED)}")


IMPLEMENTED = ("iso7401-step", "iso7401-sine-sweep", "iso7401-random-steer")
