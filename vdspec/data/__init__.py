"""Measurement data: readers (CSV/TSV/TXT, MATLAB .mat), channel mapping, SI units, resampling.

See docs/data.md. Entry points: :func:`load_runs` (all runs of a maneuver),
:func:`load_run` (one file), :func:`read_table` / :func:`channel_names` (raw columns).
"""

from vdspec.data.readers import SUPPORTED_SUFFIXES, channel_names, read_table
from vdspec.data.runs import Run, load_run, load_runs, run_names

__all__ = ["Run", "load_run", "load_runs", "run_names", "read_table", "channel_names", "SUPPORTED_SUFFIXES"]
