"""The pytest plugin in pytest's other modes (issue 14, item 3; docs/pytest.md): --lf / --ff / --sw
with part items (``[extremumN]``), the ini option ``vd_spec``, the evaluation as a session step,
JUnit links into the report, pytest-html extras and ``-p no:vdspec``.

Real pytest runs in subprocesses on small synthetic projects; one failing run of the lane change
(part items) is shared by the module.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from importlib.metadata import entry_points
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
import synthetic  # noqa: E402
import synthetic_lane_change as slc  # noqa: E402

# imported once here: pytester's in-process runs would otherwise import them anew for each run
import vdspec.data  # noqa: E402, F401
import vdspec.report  # noqa: E402, F401
import vdspec.results  # noqa: E402, F401
import vdspec.spec  # noqa: E402, F401

ROOT = Path(__file__).resolve().parents[1]


def _pytest(cwd: Path, *args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """A pytest run in its own process, free of the environment of the run that drives it."""
    clean = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST_")} | (env or {})
    return subprocess.run([sys.executable, "-m", "pytest", *args], cwd=cwd, env=clean,
                          capture_output=True, text=True, timeout=600)


def _nodes(out: str, word: str) -> list[str]:
    return re.findall(rf"^{word} (\S+)", out, re.M)


def _listed(out: str) -> list[str]:
    """The node ids of a ``--collect-only -q`` listing, in order."""
    return [line for line in out.splitlines() if "::" in line and not line.startswith(("=", " "))]


def _ini(folder: Path, text: str = "") -> None:
    (folder / "pytest.ini").write_text("[pytest]\n" + text)


# -- the shared lane-change project: 32 items, 15 of them failing, all of them parts ------------------


@pytest.fixture(scope="module")
def lane_change(tmp_path_factory):
    """A failing first run (gain 8 % too high) with a JUnit file and the report written."""
    folder = tmp_path_factory.mktemp("lane_change")
    slc.make_project(folder, model_params={"gain": 1.08})
    _ini(folder)
    run = _pytest(folder, "spec.yaml", "-q", "-rfE", "--junitxml=junit.xml", "--vd-report", "out/report.html")
    assert run.returncode == pytest.ExitCode.TESTS_FAILED, run.stdout + run.stderr
    failed = _nodes(run.stdout, "FAILED")
    assert failed and all(re.search(r"\[extremum\d\]$", n) for n in failed), failed
    return folder, run, failed


def _inline(pytester, monkeypatch, folder: Path, *args: str) -> str:
    """A pytest run in this process, started in ``folder``; its terminal output."""
    monkeypatch.chdir(folder)
    return pytester.runpytest(*args).stdout.str()


def test_last_failed_reruns_exactly_the_failed_part_items(lane_change, pytester, monkeypatch):
    folder, _, failed = lane_change
    out = _inline(pytester, monkeypatch, folder, "spec.yaml", "--lf", "-rfE")
    assert f"run-last-failure: rerun previous {len(failed)} failures" in out, out
    assert sorted(_nodes(out, "FAILED")) == sorted(failed)
    assert f"{len(failed)} failed, {32 - len(failed)} deselected" in out


def test_failed_first_orders_the_failed_part_items_first(lane_change, pytester, monkeypatch):
    folder, _, failed = lane_change
    listing = _listed(_inline(pytester, monkeypatch, folder, "spec.yaml", "--ff", "--collect-only", "-q"))
    assert len(listing) == 32
    assert sorted(listing[:len(failed)]) == sorted(failed)


def test_stepwise_stops_at_a_part_item_and_resumes_there(lane_change, pytester, monkeypatch):
    folder, _, failed = lane_change
    own_cache = ("-o", "cache_dir=.stepwise-cache")  # not the cache of the other tests
    first = _inline(pytester, monkeypatch, folder, "spec.yaml", "--sw", "-q", "-rf", *own_cache)
    assert _nodes(first, "FAILED") == failed[:1], first
    again = _inline(pytester, monkeypatch, folder, "spec.yaml", "--sw", "-rf", *own_cache)
    assert "previously failed test not found" not in again, again
    assert re.search(r"stepwise: skipping \d+ already passed items", again), again
    assert _nodes(again, "FAILED") == failed[:1]  # resumed at the part item, stopped there again


def test_every_item_id_reads_back_as_pytest_parses_it(pytester):
    """The cause of the --lf bug: a part item's structured id has to equal NodeId.parse of its text,
    the form in which the cache, --sw and xdist give node ids back (bundled example: all items)."""
    nodeid = pytest.importorskip("_pytest.nodeid", reason="pytest < 9.2 keys node ids by their text")

    class Ids:
        items: list = []

        def pytest_collection_finish(self, session):
            self.items = list(session.items)

    ids = Ids()
    rec = pytester.inline_run(str(ROOT / "requirements" / "compact_car.yaml"), "--collect-only", "-q",
                              "-p", "no:cacheprovider", "--rootdir", str(ROOT), plugins=[ids])
    assert rec.ret == 0
    parts = [i for i in ids.items if i.nodeid.endswith("]")]
    assert len(parts) >= 8
    assert [i.nodeid for i in ids.items if i.id != nodeid.NodeId.parse(i.nodeid)] == []


# -- the ini option vd_spec (collect-only runs in this process) ----------------------------------------


@pytest.fixture
def step_project(pytester):
    """The synthetic step project (7 items) in requirements/, beside an ordinary test folder."""
    synthetic.make_project(pytester.path / "requirements")
    pytester.mkdir("tests")
    (pytester.path / "tests" / "test_other.py").write_text("def test_other():\n    assert True\n")
    return pytester


def _collected(pytester, *args: str) -> list[str]:
    result = pytester.runpytest("--collect-only", "-q", "-p", "no:cacheprovider", *args)
    assert result.ret == 0, result.stdout.str() + result.stderr.str()
    return _listed(result.stdout.str())


def test_ini_vd_spec_adds_the_documents_to_the_ordinary_tests(step_project, monkeypatch):
    _ini(step_project.path, "testpaths = tests\nvd_spec = requirements/*.yaml\n")
    listing = _collected(step_project)
    assert "tests/test_other.py::test_other" in listing
    assert len([n for n in listing if n.startswith("requirements/spec.yaml::STEP::")]) == 7
    # test paths given: only those, as with testpaths
    assert _collected(step_project, "tests/test_other.py") == ["tests/test_other.py::test_other"]
    # paths relative to the ini file, wherever pytest starts
    monkeypatch.chdir(step_project.path / "tests")
    assert len(_collected(step_project)) == 8


def test_command_line_vd_spec_alone_collects_only_the_document(step_project):
    _ini(step_project.path, "testpaths = tests\nvd_spec = requirements/*.yaml\n")
    listing = _collected(step_project, "--vd-spec", "requirements/spec.yaml")
    assert len(listing) == 7 and all(n.startswith("requirements/spec.yaml::") for n in listing)
    assert len(_collected(step_project, "tests", "--vd-spec", "requirements/spec.yaml")) == 8


def test_addopts_vd_spec_no_longer_stops_the_ordinary_tests(step_project):
    _ini(step_project.path, "testpaths = tests\naddopts = --vd-spec requirements/spec.yaml\n")
    listing = _collected(step_project)
    assert "tests/test_other.py::test_other" in listing and len(listing) == 8, listing


def test_ini_pattern_matching_nothing_is_a_one_line_usage_error(step_project):
    _ini(step_project.path, "vd_spec =\n    requirements/*.yaml\n    specs/*.yml\n")
    result = step_project.runpytest("--collect-only", "-q", "-p", "no:cacheprovider")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    errors = [line for line in result.stderr.lines if line.strip()]
    assert errors == ["ERROR: vdspec: pytest.ini: vd_spec pattern 'specs/*.yml' matches no file "
                      "(patterns are relative to .)"], result.stderr.str()
    assert "Traceback" not in result.stdout.str() + result.stderr.str()


def test_the_plugin_is_registered_as_vdspec_and_can_be_disabled(step_project):
    assert [e.value for e in entry_points(group="pytest11") if e.name == "vdspec"] == ["vdspec.pytest_plugin"]
    _ini(step_project.path)
    refused = step_project.runpytest("-p", "no:vdspec", "--vd-spec", "requirements/spec.yaml")
    assert refused.ret == pytest.ExitCode.USAGE_ERROR
    assert "unrecognized arguments: --vd-spec" in refused.stderr.str()
    plain = step_project.runpytest("-p", "no:vdspec", "requirements/spec.yaml", "--collect-only", "-q")
    assert "::" not in plain.stdout.str() and plain.ret != 0  # a YAML file nothing collects
    assert step_project.runpytest("-p", "no:vdspec", "tests", "-q").ret == 0


# -- one run of the step project: evaluation step, coverage link, pytest-html ---------------------------


LOGGING_CONFTEST = """\
import os

def pytest_runtest_setup(item):
    with open(os.environ["VDSPEC_TEST_LOG"], "a") as f:
        f.write("setup " + item.nodeid + "\\n")
"""

GAP = """\
    - id: REQ-3
      title: Roll
      text: Roll gain within 10 %.
      derived_from: [RE-1]
    """


def _logging_project(folder: Path) -> Path:
    """The step project (3 runs, REQ-3 verified by nothing) whose simulations and item setups log."""
    synthetic.make_project(folder, n_runs=3, extra_requirements=GAP)
    _ini(folder)
    model = folder / "model.py"
    model.write_text(model.read_text() + (  # every simulation leaves a line in the log the setups write
        "\n_inner = simulate\n\ndef simulate(t, inputs, parameters):\n"
        "    import os\n    open(os.environ['VDSPEC_TEST_LOG'], 'a').write('simulate\\n')\n"
        "    return _inner(t, inputs, parameters)\n"))
    (folder / "conftest.py").write_text(LOGGING_CONFTEST)
    return folder / "order.log"


@pytest.fixture(scope="module")
def step_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("step")
    log = _logging_project(folder)
    html = ["--html=ph.html", "--self-contained-html"] if _has_pytest_html() else []
    run = _pytest(folder, "spec.yaml", "--vd-no-cache", "--junitxml=junit.xml", "--vd-report", "r.html",
                  "-p", "no:cacheprovider", *html, env={"VDSPEC_TEST_LOG": str(log)})
    assert run.returncode == pytest.ExitCode.TESTS_FAILED, run.stdout + run.stderr  # the gap of REQ-3
    return folder, run, log


def _has_pytest_html() -> bool:
    try:
        import pytest_html  # noqa: F401
    except ImportError:
        return False
    return True


def _assert_evaluated_first(run: subprocess.CompletedProcess, log: Path, junit: Path) -> None:
    lines = log.read_text().splitlines()
    first_setup = next(i for i, line in enumerate(lines) if line.startswith("setup "))
    assert lines[:first_setup] == ["simulate"] * 3 and "simulate" not in lines[first_setup:], lines
    assert re.search(r"^evaluation \(simulation \+ analysis, before the first item\): \d+\.\d\d s$",
                     run.stdout, re.M), run.stdout
    suite = ET.parse(junit).getroot().find("testsuite")
    assert suite is not None
    props = [(p.get("name"), p.get("value")) for p in suite.iterfind("properties/property")]
    assert [name for name, _ in props] == ["vdspec_evaluation_seconds:spec.yaml"]
    assert float(props[0][1]) > 0


def test_evaluation_runs_before_the_first_item_and_is_reported_per_session(step_run):
    folder, run, log = step_run
    _assert_evaluated_first(run, log, folder / "junit.xml")


def test_under_xdist_the_evaluation_is_the_controllers_session_step(tmp_path):
    log = _logging_project(tmp_path)
    run = _pytest(tmp_path, "spec.yaml", "--vd-no-cache", "--junitxml=junit.xml", "-p", "no:cacheprovider",
                  "-n", "1", env={"VDSPEC_TEST_LOG": str(log)})
    assert run.returncode == pytest.ExitCode.TESTS_FAILED, run.stdout + run.stderr
    _assert_evaluated_first(run, log, tmp_path / "junit.xml")


# -- JUnit links into the report ----------------------------------------------------------------------


def test_junit_cases_link_to_their_anchor_in_the_report(lane_change):
    folder, _, failed = lane_change
    html = (folder / "out" / "report.html").read_text()
    ids = set(re.findall(r'\bid="([^"]+)"', html))
    cases = ET.parse(folder / "junit.xml").getroot().iter("testcase")
    links = {}
    for case in cases:
        props = {p.get("name"): p.get("value") for p in case.iterfind("properties/property")}
        links[(case.get("classname"), case.get("name"))] = props.get("vdspec_report")
    assert len(links) == 32 and None not in links.values(), links
    for name, link in links.items():
        path, _, anchor = link.partition("#")
        assert path == "out/report.html" and anchor in ids, (name, link)
    # a part item's own cell or row: the check's anchor, not only its table's
    *_, criterion, signal, comparison = failed[0].split("::")
    assert links[(f"spec.yaml.DLC.{criterion}.{signal}", comparison)] == (
        "out/report.html#check-DLC-" + re.sub(r"[^\w.-]+", "-", "::".join((criterion, signal, comparison))).strip("-"))


def test_a_coverage_gap_links_to_its_requirement_row(step_run):
    folder, _, _ = step_run
    case = next(c for c in ET.parse(folder / "junit.xml").getroot().iter("testcase") if c.get("name") == "REQ-3")
    props = {p.get("name"): p.get("value") for p in case.iterfind("properties/property")}
    assert props["vdspec_report"] == "r.html#req-REQ-3"
    assert 'id="req-REQ-3"' in (folder / "r.html").read_text()


# -- pytest-html --------------------------------------------------------------------------------------


def test_pytest_html_gets_each_items_table_and_plot(step_run):
    if not _has_pytest_html():
        pytest.skip("pytest-html is not installed (pip install pytest-html)")
    import html as htmllib

    folder, _, _ = step_run
    page = (folder / "ph.html").read_text()
    blob = re.search(r'data-jsonblob="([^"]*)"', page)
    assert blob is not None, "pytest-html 4 keeps its results in data-jsonblob"
    tests = {k: v for k, v in json.loads(htmllib.unescape(blob.group(1)))["tests"].items() if "::coverage::" not in k}
    assert len(tests) == 7
    for nodeid, reports in tests.items():
        contents = [e["content"] for r in reports for e in r.get("extras") or () if e.get("format_type") == "html"]
        assert any("<table" in c for c in contents), nodeid
        assert any("<figure" in c and "<svg" in c for c in contents), nodeid
    gain = [e["content"] for r in tests["spec.yaml::STEP::C-GAIN::yaw_rate::average_of_metrics"]
            for e in r["extras"]]
    assert 'id="check-STEP-C-GAIN-yaw_rate-average_of_metrics"' in gain[0]  # the table holding its column


def test_vdspec_modules_are_not_assertion_rewritten_but_tests_are(tmp_path):
    """pytest marks every module of a plug-in's distribution for assertion rewriting; the plugin
    takes vdspec's out (issue 9: ~0.2-1 s per session), test files keep theirs."""
    (tmp_path / "test_loaders.py").write_text(
        "import vdspec.results, vdspec.report.html\n"
        "from _pytest.assertion.rewrite import AssertionRewritingHook\n"
        "def test_loaders():\n"
        "    assert not isinstance(vdspec.results.__loader__, AssertionRewritingHook)\n"
        "    assert not isinstance(vdspec.report.html.__loader__, AssertionRewritingHook)\n"
        "    assert isinstance(__loader__, AssertionRewritingHook)\n"
        "def test_tests_keep_rewriting():\n"
        "    x = [1, 2]\n"
        "    assert x == [1, 3]\n")
    done = _pytest(tmp_path, "-q", "-p", "no:cacheprovider", "test_loaders.py")
    assert "1 failed, 1 passed" in done.stdout, done.stdout + done.stderr
    assert "At index 1 diff: 2 != 3" in done.stdout  # rewritten: pytest explains the assert
