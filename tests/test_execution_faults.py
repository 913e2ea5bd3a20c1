"""A model that hangs, raises, exits or crashes never takes vdspec down (docs/execution.md).

Each fault of a Python model and of a C FMU (built from a copy of the bundled sources with the
fault added) runs through ``vdspec run``: the maneuver's checks ERROR with one message naming
the runs, the model and what happened, the report and the JSON are written, the exit status is 2
(never 0), and no worker process is left behind.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from execution_helpers import ROOT, children, faulty_fmu, fmu_project, python_project, workers_of

from vdspec.cli import main
from vdspec.models import display_path

EXPECTED_PY = {
    "hang": "did not finish the run within 2 s (model.timeout); it was stopped",
    "raise": "raised ValueError: tyre model: negative vertical load at line",
    "sys_exit": "called sys.exit(3) at line",
    "os_exit": "ended its worker process with exit status 0 during the run",
    "segfault": "killed by SIGSEGV, a segmentation fault",
    "memory": "ran out of memory",
}
OUTPUT_PY = {"os_exit": "model: giving up", "segfault": "model: reading the tyre table"}

EXPECTED_C = {
    "div_zero": ("killed by SIGFPE, an arithmetic error", "single_track: dividing by zero at t = 0.51"),
    "abort": ("killed by SIGABRT, an abort", "single_track: assertion failed at t = 0.51"),
    "hang": ("did not finish the run within 2 s (model.timeout)", None),
}


def _run(spec: Path, tmp_path: Path, *extra: str) -> tuple[int, dict, str]:
    out_json, out_html = tmp_path / "out" / "r.json", tmp_path / "out" / "r.html"
    status = main(["run", str(spec), "--json", str(out_json), "--html", str(out_html), "--no-cache", *extra])
    assert out_json.is_file() and out_html.is_file(), "the report must be written"
    return status, json.loads(out_json.read_text()), out_html.read_text()


@pytest.mark.parametrize("fault", sorted(EXPECTED_PY))
def test_python_model_fault_is_an_error_of_its_runs(tmp_path, capsys, fault):
    spec = python_project(tmp_path / "p", fault)
    before = children()
    start = time.monotonic()
    status, doc, html = _run(spec, tmp_path, "--workers", "2")
    elapsed = time.monotonic() - start
    assert status == 3  # checks not evaluated
    err = capsys.readouterr().err
    expected = EXPECTED_PY[fault]
    assert expected in err
    assert "run run01 (" in err and "run run03 (" in err and "model.py" in err
    if fault in OUTPUT_PY:
        assert f"its last output:\n    {OUTPUT_PY[fault]}" in err
    checks = doc["maneuvers"][0]["checks"]
    assert checks and all(c["verdict"] == "ERROR" and expected in c["message"] for c in checks)
    assert expected.split(" (")[0] in html
    assert children() == before, "no worker process may be left"
    if fault == "hang":  # 3 runs on 2 workers, 2 s each: two rounds, not forever
        assert elapsed < 30


def test_a_fault_stops_only_its_maneuver_and_names_only_its_run(tmp_path, capsys):
    """run03 of STEP is longer than the others and the model crashes on it; STEP-B goes on."""
    import synthetic

    spec = python_project(tmp_path / "p", "segfault", condition="t[-1] > 7.5")
    synthetic.write_runs(tmp_path / "p" / "runs", n_runs=3, duration=7.0)
    long = synthetic.write_runs(tmp_path / "long", n_runs=3, duration=8.0)
    (tmp_path / "p" / "runs" / "run03.csv").write_bytes(long[2].read_bytes())
    synthetic.write_runs(tmp_path / "p" / "runs_b", n_runs=3, duration=7.0)
    text = spec.read_text()
    block = text[text.index("  - id: STEP"):]
    spec.write_text(text + block.replace("id: STEP", "id: STEP-B", 1).replace("runs/run*", "runs_b/run*")
                    .replace("id: C-", "id: B-"))
    status, doc, _ = _run(spec, tmp_path)
    assert status == 3  # checks not evaluated
    step, other = doc["maneuvers"]
    assert step["error"] and "run run03 (" in step["error"] and "run run01" not in step["error"]
    assert "SIGSEGV" in step["error"]
    assert other["error"] is None
    assert {c["verdict"] for c in other["checks"]} <= {"PASS", "FAIL"}


@pytest.mark.parametrize("executor", ["processes", "serial"])
def test_python_model_load_failure_is_reported_once_for_all_runs(tmp_path, capsys, executor):
    spec = python_project(tmp_path / "p")
    model = tmp_path / "p" / "model.py"
    model.write_text("import numpy as np\nraise RuntimeError('no licence for the tyre model')\n" + model.read_text())
    status, doc, _ = _run(spec, tmp_path, "--executor", executor)
    assert status == 3  # checks not evaluated
    message = doc["maneuvers"][0]["error"]
    assert message.count("importing the model file") == 1
    assert "raised RuntimeError: no licence for the tyre model at line 2" in message
    assert "run run01 (" in message and "run run03 (" in message


def test_serial_executor_bounds_a_python_model_that_hangs(tmp_path, capsys):
    spec = python_project(tmp_path / "p", "hang", n_runs=2, timeout="1 s")
    status, doc, _ = _run(spec, tmp_path, "--executor", "serial")
    assert status == 3  # checks not evaluated
    assert "did not finish the run within 1 s (model.timeout)" in doc["maneuvers"][0]["error"]


@pytest.fixture(scope="module")
def c_fmus(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("faulty_fmus")
    return {fault: faulty_fmu(folder / fault, fault) for fault in EXPECTED_C}


@pytest.mark.parametrize("fault", sorted(EXPECTED_C))
def test_c_fmu_fault_is_an_error_of_its_runs(tmp_path, capsys, c_fmus, fault):
    spec = fmu_project(tmp_path / "p", c_fmus[fault])
    before = children()
    status, doc, html = _run(spec, tmp_path, "--workers", "2")
    assert status == 3  # checks not evaluated
    err = capsys.readouterr().err
    expected, output = EXPECTED_C[fault]
    assert expected in err
    assert f"the FMU {display_path(c_fmus[fault])}" in err
    assert "run run01 (" in err and "run run03 (" in err
    if output:
        assert f"its last output:\n    {output}" in err
    assert all(c["verdict"] == "ERROR" for c in doc["maneuvers"][0]["checks"])
    assert children() == before


def test_a_crashed_worker_is_replaced(tmp_path, c_fmus):
    """The FMU aborts on every run; each of 3 runs gets its own fault from a fresh worker, and a
    good FMU then runs on the same executor."""
    from vdspec.execution.executors import ProcessExecutor
    from vdspec.execution.simulator import ExecutionSettings, Simulator
    from vdspec.spec import load_spec

    spec = load_spec(fmu_project(tmp_path / "bad", c_fmus["abort"]))
    with Simulator(spec, ExecutionSettings.resolve(spec, workers=1, cache=False)) as sim:
        from vdspec.data import load_runs

        runs = load_runs(spec.maneuvers[0], 0.01)
        pending = [sim.submit_run(r) for r in runs]
        with pytest.raises(Exception) as info:
            sim.gather(pending)
        assert info.value.message.count("SIGABRT") == 1  # one message for the three runs
        assert isinstance(sim.executor, ProcessExecutor)
        assert len(sim.executor.pids()) <= 1


def _interrupt(tmp_path: Path, sig: int) -> tuple[int, str, Path]:
    spec = python_project(tmp_path / "p", "hang", timeout="5 min")
    report = tmp_path / "r.html"
    report.write_text("the previous report")
    # SIGINT as a terminal delivers it, whatever this run inherited: a shell's background job
    # (`cmd &` without job control) ignores SIGINT, and Python keeps an ignored SIGINT ignored
    proc = subprocess.Popen([sys.executable, "-m", "vdspec.cli", "run", str(spec), "--html", str(report),
                             "--json", str(tmp_path / "r.json"), "--no-cache"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 60
    while len(workers_of(proc.pid)) < 2 and time.monotonic() < deadline:
        time.sleep(0.1)
    assert workers_of(proc.pid), "the workers did not start"
    time.sleep(1.0)  # the workers are in the model's endless loop now
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    left = workers_of(proc.pid)
    return proc.returncode, err, report, left


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_stops_the_workers_and_writes_nothing(tmp_path, sig, status):
    returncode, err, report, left = _interrupt(tmp_path, sig)
    assert returncode == status
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "no result was written" in lines[0], err
    assert "Traceback" not in err
    assert report.read_text() == "the previous report"
    assert not (tmp_path / "r.json").exists()
    assert not left, "the workers must be stopped"
