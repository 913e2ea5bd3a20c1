"""Each measurement file is read once per session (issue 9): the run checks of ``load_spec`` keep
what they read and the analysis takes it (``vdspec.data.runs.hand_on``); a file changed in between
is read again, and the kept runs stay within their budget."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
import synthetic  # noqa: E402

from vdspec.data import runs as runs_module  # noqa: E402
from vdspec.execution import ExecutionSettings  # noqa: E402
from vdspec.results import validate  # noqa: E402
from vdspec.spec.loader import load_spec  # noqa: E402


@pytest.fixture
def reads(monkeypatch):
    """Paths `load_run` actually read, in order."""
    seen: list[Path] = []
    real = runs_module.load_run

    def counted(path, channels, sample_time, *layout):
        seen.append(Path(path))
        return real(path, channels, sample_time, *layout)

    monkeypatch.setattr(runs_module, "load_run", counted)
    monkeypatch.setattr(runs_module, "_handed", {})
    monkeypatch.setattr(runs_module, "_handed_bytes", 0)
    return seen


def _validate(spec_path: Path) -> dict:
    return validate(load_spec(spec_path), ExecutionSettings(executor="serial", cache=False))


def test_check_then_analysis_reads_every_file_once(tmp_path, reads):
    spec_path = synthetic.make_project(tmp_path)
    files = sorted((tmp_path / "runs").glob("*.csv"))
    doc = _validate(spec_path)
    assert sorted(reads) == files  # once each: the analysis took what the check read
    assert runs_module._handed == {} and runs_module._handed_bytes == 0  # handed on, not kept
    assert doc["summary"]["checks"] > 0


def test_the_results_are_those_of_a_fresh_read(tmp_path, reads, monkeypatch):
    spec_path = synthetic.make_project(tmp_path)
    handed = _validate(spec_path)
    monkeypatch.setattr(runs_module, "HAND_ON_BUDGET", 0)  # nothing kept: the analysis reads again
    fresh = _validate(spec_path)
    assert len(reads) == 2 * 5 + 5
    assert json.dumps(handed["maneuvers"], sort_keys=True) == json.dumps(fresh["maneuvers"], sort_keys=True)


def test_a_file_changed_after_the_check_is_read_again(tmp_path, reads):
    spec_path = synthetic.make_project(tmp_path)
    spec = load_spec(spec_path)
    changed = sorted((tmp_path / "runs").glob("*.csv"))[0]
    st = changed.stat()
    changed.write_text(changed.read_text().replace("\n", "\r\n"))  # re-exported: same data, new file
    os.utime(changed, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))
    reads.clear()
    validate(spec, ExecutionSettings(executor="serial", cache=False))
    assert reads == [changed]  # the others were taken from the check


def test_the_budget_bounds_what_is_kept(tmp_path, reads, monkeypatch):
    spec_path = synthetic.make_project(tmp_path)
    run = runs_module.load_run(sorted((tmp_path / "runs").glob("*.csv"))[0],
                               load_spec(spec_path).maneuvers[0].channels, 0.01)
    monkeypatch.setattr(runs_module, "_handed", {})
    monkeypatch.setattr(runs_module, "_handed_bytes", 0)
    monkeypatch.setattr(runs_module, "HAND_ON_BUDGET", 2 * runs_module._run_bytes(run))
    reads.clear()
    load_spec(spec_path)
    assert len(runs_module._handed) == 2 and runs_module._handed_bytes <= runs_module.HAND_ON_BUDGET
