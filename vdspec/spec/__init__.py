"""The simulation requirements document: YAML with line marks, schema, checks, dataclasses.

    from vdspec.spec import load_spec, check_spec
    spec = load_spec("requirements/compact_car.yaml")     # SpecError with every problem
    problems = check_spec("requirements/compact_car.yaml")  # list[Problem], sorted, never raises

The schema is documented in docs/spec-schema.md.
"""

from vdspec.spec.loader import SCHEMA_VERSION, check_spec, load_spec
from vdspec.spec.model import (
    COMPARISONS,
    Allowance,
    ChannelMap,
    Criterion,
    Maneuver,
    ModelSpec,
    ModelVariable,
    Project,
    RealEvent,
    Requirement,
    Spec,
)

__all__ = [
    "SCHEMA_VERSION",
    "COMPARISONS",
    "Allowance",
    "ChannelMap",
    "Criterion",
    "Maneuver",
    "ModelSpec",
    "ModelVariable",
    "Project",
    "RealEvent",
    "Requirement",
    "Spec",
    "check_spec",
    "load_spec",
]
