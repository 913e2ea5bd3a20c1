"""pytest integration (docs/design.md section 5): every acceptance criterion becomes test items.

``pytest --vd-spec requirements/x.yaml`` collects one item per criterion x signal x comparison:

    requirements/x.yaml::STEP-70::C-GAIN::yaw_rate::average_of_metrics

The hierarchy is real (spec file > maneuver > criterion > signal > comparison), so any prefix of
that node id selects. Loading, simulating and processing a spec happens once per session, on the
first item that needs it; an item only reads its numbers. A broken spec is a collection error
with its location, never a traceback.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from vdspec.criteria import VERDICT_MEANING
from vdspec.errors import VdspecError
from vdspec.plugins import part_title, plugin_for
from vdspec.spec.model import node_id


@dataclass
class _Session:
    """vdspec's state of one pytest session (kept in ``config.stash``)."""

    specs: dict[Path, Path] = field(default_factory=dict)  # resolved -> as given
    files: list[Any] = field(default_factory=list)  # the SpecFile (or _Detached) of each document
    shared: dict | None = None  # on an xdist worker: the controller's results documents
    shared_path: str | None = None  # on the controller: the file they are passed in
    output_error: VdspecError | None = None  # --vd-json / --vd-report could not be written


_SESSION = pytest.StashKey[_Session]()


def _state(config) -> _Session:
    return config.stash.setdefault(_SESSION, _Session())


def pytest_addoption(parser):
    group = parser.getgroup("vdspec", "vehicle-dynamics model validation")
    group.addoption("--vd-spec", action="append", default=[], metavar="PATH",
                    help="simulation requirements document to validate (repeatable)")
    group.addoption("--vd-json", metavar="PATH", default=None,
                    help="write the results JSON here (one spec), or into this folder (several)")
    group.addoption("--vd-report", metavar="PATH", default=None,
                    help="write the HTML traceability report here (one spec), or into this folder")
    group.addoption("--vd-executor", metavar="NAME", default=None,
                    help="where simulations run: serial, processes (default) or dask[=ADDRESS]")
    group.addoption("--vd-workers", metavar="N", type=int, default=None,
                    help="worker processes for the simulations (default: one per core)")
    group.addoption("--vd-no-cache", action="store_true", default=False,
                    help="neither read nor write the simulation cache")
    group.addoption("--vd-cache-dir", metavar="DIR", default=None,
                    help="simulation cache folder (default: .vdspec-cache beside each spec)")


def _check_execution_options(config) -> None:
    """A bad --vd-executor / --vd-workers is one usage error, not an error of every item."""
    if config.getoption("vd_executor") is None and config.getoption("vd_workers") is None:
        return  # nothing to check: keep a plain pytest session free of vdspec's imports
    from vdspec.execution import ExecutionSettings, UsageError

    try:
        ExecutionSettings.resolve(None, executor=config.getoption("vd_executor"),
                                  workers=config.getoption("vd_workers"))
    except UsageError as exc:
        raise pytest.UsageError(f"vdspec: {exc.message}" + (f" ({exc.hint})" if exc.hint else "")) from None


def _validate(config, spec) -> dict:
    """The results document of a spec with the session's execution options (docs/execution.md)."""
    from vdspec.execution import ExecutionSettings
    from vdspec.results import validate

    settings = ExecutionSettings.resolve(
        spec, executor=config.getoption("vd_executor"), workers=config.getoption("vd_workers"),
        cache=False if config.getoption("vd_no_cache") else None,
        cache_dir=config.getoption("vd_cache_dir"))
    return validate(spec, settings)


def pytest_configure(config):
    _check_execution_options(config)
    config.addinivalue_line("markers", "requirement(id): the requirement an item verifies")
    config.addinivalue_line("markers", "maneuver(id): the maneuver an item belongs to")
    specs = [Path(p) for p in config.getoption("vd_spec")]
    # a requirements document named as a test path (or a node id in it) needs no --vd-spec
    for arg in config.args:
        path = Path(arg.split("::")[0])
        if path.suffix in (".yaml", ".yml") and path.is_file() and _is_spec(path) and path not in specs:
            specs.append(path)
    state = _state(config)
    state.specs = {p.resolve(): p for p in specs}
    state.files = []
    if specs:
        from _pytest.config import Config

        explicit = config.args_source == Config.ArgsSource.ARGS
        args = list(config.args) if explicit else []
        named = {Path(a.split("::")[0]).resolve() for a in args}
        args += [str(p) for p in specs if p.resolve() not in named]
        config.args[:] = args


def _is_spec(path: Path) -> bool:
    """A YAML file whose first key is `vdspec:` (the schema version)."""
    try:
        with open(path, encoding="utf-8") as f:
            for line in f:
                if line.strip() and not line.lstrip().startswith("#"):
                    return line.startswith("vdspec:")
    except (OSError, UnicodeDecodeError):
        return False
    return False


def pytest_collect_file(file_path: Path, parent):
    if file_path.resolve() in _state(parent.config).specs:
        return SpecFile.from_parent(parent, path=file_path)
    return None


def _add_marker(node, prefix: str, ident: str) -> None:
    """A marker named after an id (REQ-1 -> REQ_1), registered so -m and --strict-markers work."""
    name = prefix + re.sub(r"\W", "_", ident)
    node.config.addinivalue_line("markers", f"{name}: items of {ident}")
    node.add_marker(name)


class SpecFile(pytest.File):
    """A simulation requirements document; validation runs once, on first use."""

    _doc: dict | None = None
    _error: Exception | None = None

    def collect(self):
        from vdspec.spec import load_spec

        self.spec = load_spec(self.path)
        _state(self.config).files.append(self)
        for m in self.spec.maneuvers:
            yield ManeuverNode.from_parent(self, name=m.id, maneuver=m)
        gaps = [w for w in self.spec.warnings if getattr(w, "code", None) == "not-covered"]
        if gaps:
            yield CoverageNode.from_parent(self, name="coverage", gaps=gaps)

    def results(self) -> dict:
        if self._doc is None:
            if self._error is not None:  # a bug already reported by the first item: not again
                raise self._error
            try:
                self._doc = _controller_results(self.config, self.path) or _validate(self.config, self.spec)
            except Exception as exc:
                self._error = exc
                raise
            self._checks = {c["node"]: c for m in self._doc["maneuvers"] for c in m["checks"]}
        return self._doc

    def check(self, node: str) -> dict:
        self.results()
        return self._checks[node]

    def repr_failure(self, excinfo, style=None):
        if isinstance(excinfo.value, VdspecError):
            return f"vdspec: the requirements document {self.path} has problems:\n{excinfo.value}"
        return super().repr_failure(excinfo)


class ManeuverNode(pytest.Collector):
    def __init__(self, *, maneuver, **kw):
        super().__init__(**kw)
        self.maneuver = maneuver
        self.add_marker(pytest.mark.maneuver(maneuver.id))
        _add_marker(self, "maneuver_", maneuver.id)

    def collect(self):
        for c in self.maneuver.criteria:
            yield CriterionNode.from_parent(self, name=c.id, criterion=c)


class CriterionNode(pytest.Collector):
    def __init__(self, *, criterion, **kw):
        super().__init__(**kw)
        self.criterion = criterion
        for rid in criterion.verifies:
            self.add_marker(pytest.mark.requirement(rid))
            _add_marker(self, "", rid)

    def collect(self):
        for s in self.criterion.signals:
            yield SignalNode.from_parent(self, name=s, criterion=self.criterion)


class SignalNode(pytest.Collector):
    def __init__(self, *, criterion, **kw):
        super().__init__(**kw)
        self.criterion = criterion

    def collect(self):
        for signal, comparison, part in self.criterion.checks():
            if signal == self.name:
                yield CheckItem.from_parent(self, name=comparison + (f"[{part}]" if part else ""),
                                            criterion=self.criterion, signal=signal,
                                            comparison=comparison, part=part)


class CoverageNode(pytest.Collector):
    """V-model gaps (seed 3.3): one failing item per requirement that no criterion verifies."""

    def __init__(self, *, gaps, **kw):
        super().__init__(**kw)
        self.gaps = gaps

    def collect(self):
        spec = _spec_file(self).spec
        verified = {rid for c in spec.criteria() for rid in c.verifies}
        for r in spec.requirements:
            if r.waived is None and r.id not in verified:
                problem = next((g for g in self.gaps if r.id in g.message), self.gaps[0])
                yield CoverageItem.from_parent(self, name=r.id, problem=problem)


class CoverageGap(Exception):
    pass


class CoverageItem(pytest.Item):
    def __init__(self, *, problem, **kw):
        super().__init__(**kw)
        self.problem = problem
        self.user_properties.append(("requirement", self.name))
        self.user_properties.append(("verdict", "NOT COVERED"))
        self.add_marker(pytest.mark.requirement(self.name))
        _add_marker(self, "", self.name)

    def runtest(self):
        raise CoverageGap(str(self.problem))

    def repr_failure(self, excinfo, style=None):
        if isinstance(excinfo.value, CoverageGap):
            return f"NOT COVERED: {excinfo.value}"
        return super().repr_failure(excinfo)

    def reportinfo(self):
        return self.path, None, f"coverage of {self.name}"


class VdspecCheckWarning(UserWarning):
    """A warning on a passing check (criteria.WARNING_CODES): the PASS holds, but the input fits
    the method only partly. ``-W error::vdspec.pytest_plugin.VdspecCheckWarning`` fails them."""


class CheckFailed(Exception):
    """A check whose verdict is FAIL or ERROR; carries the check's part of the results."""

    def __init__(self, check: dict):
        super().__init__(check["message"])
        self.check = check


def _spec_file(node) -> SpecFile:
    """The requirements document a vdspec node was collected from."""
    spec_file = node.getparent(SpecFile)
    if spec_file is None:
        raise RuntimeError(f"{node.nodeid} is not inside a vdspec document")  # not a user error
    return spec_file


class CheckItem(pytest.Item):
    def __init__(self, *, criterion, signal, comparison, part=None, **kw):
        super().__init__(**kw)
        self.criterion = criterion
        self.signal = signal
        self.comparison = comparison
        self.spec_file = _spec_file(self)
        self.node = node_id(criterion, signal, comparison, part)
        self.user_properties.append(("requirements", ",".join(criterion.verifies)))
        for rid in criterion.verifies:
            self.user_properties.append(("requirement", rid))
        self.user_properties.append(("maneuver", criterion.maneuver))
        self.user_properties.append(("metric", criterion.metric))

    def setup(self):
        # a check that could not be evaluated is a pytest error, not a failure of the model
        check = self.spec_file.check(self.node)
        if check["verdict"] == "ERROR":
            self.user_properties.append(("verdict", "ERROR"))
            raise CheckFailed(check)

    def runtest(self):
        check = self.spec_file.check(self.node)
        self.user_properties.append(("verdict", check["verdict"]))
        for w in check.get("warnings") or ():
            self.user_properties.append(("warning", f"{w['code']}: {w['message']}"))
        if check["verdict"] == "N/A":
            pytest.skip(check["message"] or "not applicable")
        if check["verdict"] != "PASS":
            raise CheckFailed(check)
        for w in check.get("warnings") or ():  # shown in pytest's warnings summary, per item
            warnings.warn(VdspecCheckWarning(f"{self.node}: {w['code']}: {w['message']}"), stacklevel=1)

    def _repr_failure_py(self, excinfo, style=None):
        # setup errors are rendered through here, not through repr_failure
        if isinstance(excinfo.value, (CheckFailed, VdspecError)):
            return self.repr_failure(excinfo)
        return super()._repr_failure_py(excinfo, style=style)

    def repr_failure(self, excinfo, style=None):
        if isinstance(excinfo.value, CheckFailed):
            return format_check(excinfo.value.check, self.spec_file.results())
        if isinstance(excinfo.value, VdspecError):
            return str(excinfo.value)
        return super().repr_failure(excinfo)

    def reportinfo(self):
        return self.spec_file.path, self.criterion.loc.line - 1 if self.criterion.loc.line else None, \
            f"{self.criterion.id} {self.criterion.metric} of {self.signal} ({self.name})"


def _fmt(v, scale: float = 1.0) -> str:
    if v is None:
        return "—"
    return f"{v * scale:.4g}"


def _widths(allowance: dict) -> str:
    """"±w", or "-a / +b" where a percentage of the interval's bounds widens them unequally."""
    lo, hi = allowance.get("lower_width"), allowance.get("upper_width")
    if lo is not None and hi is not None and abs(lo - hi) > 1e-12 * max(abs(lo), abs(hi)):
        return f"-{_fmt(lo)} / +{_fmt(hi)}"
    return f"±{_fmt(allowance['width'])}"


def format_check(check: dict, doc: dict) -> str:
    """A failed check in the layout of the seed's tables 4.3-4.10."""
    verdict = check["verdict"]
    maneuver = next(m for m in doc["maneuvers"] if any(c["node"] == check["node"] for c in m["checks"]))
    part = f", {part_title(maneuver['type'], check['part'])}" if check.get("part") else ""
    head = (f"{check['criterion']}: {check['metric_title']} of {check['signal']}{part}, "
            f"{check['comparison'].replace('_', ' ')} (verifies {', '.join(check['verifies'])})")
    lines = [head]
    if check.get("experiment") is None:
        lines.append(f"Result: {verdict} ({VERDICT_MEANING[verdict]}): {check['message']}")
        return "\n".join(lines)
    unit = check.get("unit") or ""
    scale = 1.0
    plugin = plugin_for(maneuver["type"])
    own_rows = plugin.check_rows(check) if plugin is not None else None
    if check["comparison"] == "edz" and own_rows is None:
        sig = maneuver["signals"].get(check["signal"], {})
        scale, unit = sig.get("display_scale", 1.0), sig.get("display_unit", "")
        e = check["edz"] or {}
        rows = [("Largest magnitude of the experimental mean", _fmt(check["experiment"]["value"], scale)),
                ("Allowance", f"{check['allowance']['text']} = {_fmt(e.get('allowance_width'), scale)}"
                 if check.get("allowance") else "none (confidence interval only)"),
                ("Excluded window", "none" if e.get("exclude") is None
                 else f"{_fmt(e['exclude'][0])} … {_fmt(e['exclude'][1])} s"),
                ("Judged samples", _fmt(e.get("samples"))),
                ("Samples outside the EDZ",
                 f"{_fmt(e.get('outside'))} ({100 * (e.get('fraction_outside') or 0):.1f} %)"),
                ("First exit", f"{_fmt(e.get('first_exit'))} s"),
                ("Largest excess", _fmt(e.get("max_excess"), scale)),
                ("RMS error", _fmt((check.get("error") or {}).get("absolute"), scale))]
    elif own_rows is not None:
        rows = list(own_rows)
    elif check["comparison"] == "band":
        rows = _band_rows(check)
    else:
        exp, b = check["experiment"], check.get("bounds") or {}
        err = check.get("error") or {}
        pct = err.get("percent")
        allowance = check.get("allowance")
        label = ("Average of experimental metrics" if check["comparison"] == "average_of_metrics"
                 else "Metrics of average experiment")
        sim_label = ("Average of simulation metrics" if check["comparison"] == "average_of_metrics"
                     else "Metrics of average simulation")
        rows = [(label, _fmt(exp.get("value")))]
        if check["comparison"] == "average_of_metrics":
            level = f"{100 * doc['project']['confidence']:g} % CI, n = {exp.get('n')}"
            rows += [(f"Upper bound ({level})", _fmt(exp.get("upper"))),
                     (f"Lower bound ({level})", _fmt(exp.get("lower")))]
        rows += [("Allowance", f"{allowance['text']} = {_widths(allowance)}" if allowance else "none"),
                 ("Accepted range", f"{_fmt(b.get('lower'))} … {_fmt(b.get('upper'))}"),
                 (sim_label, _fmt((check.get("simulation") or {}).get("value"))),
                 ("Error percentage", "—" if pct is None else f"{pct:.2f} %"),
                 ("Absolute error", _fmt(err.get("absolute")))]
    m = check.get("margin") or {}
    if m.get("value") is not None and own_rows is None:
        share = m.get("share")
        rows.append(("Margin to the nearest bound", _fmt(m["value"], scale) + ("" if share is None else
                                                                      f" ({100 * share:.3g} % of the accepted width)")))
    rows.append(("Result", f"{verdict} ({VERDICT_MEANING[verdict]})"))
    width = max(len(r[0]) for r in rows)
    lines.append(f"  {'':{width}}  in {unit}" if unit else "")
    lines += [f"  {k:{width}}  {v}" for k, v in rows]
    if check["message"]:
        lines.append(f"  {check['message']}")
    lines += [f"  warning ({w['code']}): {w['message']}" for w in check.get("warnings") or ()]
    return "\n".join(line for line in lines if line != "")


def _band_rows(check: dict) -> list[tuple[str, str]]:
    """A frequency-response curve check (seed 4.4.3): judged band, allowance, validity limit."""
    b = check.get("band") or {}
    quantity = b.get("quantity", check["metric"])
    unit = " deg" if quantity == "phase" else ""
    allowance = check.get("allowance")
    limit = b.get("validity_limit")
    judged = b.get("judged") or [None, None]
    declared = b.get("f_range") or [None, None]
    return [("Declared frequency range", f"{_fmt(declared[0])} … {_fmt(declared[1])} Hz"),
            ("Judged band (coherent in every run)", f"{_fmt(judged[0])} … {_fmt(judged[1])} Hz"),
            ("Allowance", f"{allowance['text']} = ±{_fmt(allowance['width'])}{unit}" if allowance
             else "none (confidence interval only)"),
            ("Judged bins", _fmt(b.get("bins"))),
            ("Bins outside the interval", _fmt(b.get("outside"))),
            ("First exit", f"{_fmt(b.get('first_exit'))} Hz"),
            ("Largest excess", f"{_fmt(b.get('max_excess'))}{unit}"),
            ("Validity limit", f"{quantity} not invalid up to {_fmt(limit)} Hz" if limit is not None
             else f"{quantity} invalid from the first judged bin")]


def _targets(option: str | None, files: list[SpecFile], suffix: str) -> list[tuple[SpecFile, Path]]:
    if not option or not files:
        return []
    out = Path(option)
    if len(files) == 1 and out.suffix:
        return [(files[0], out)]
    return [(f, out / f"{f.path.stem}{suffix}") for f in files]


class _Detached:
    """A spec validated outside collection: on an xdist controller, which collects nothing."""

    def __init__(self, config, path: Path):
        from vdspec.spec import load_spec

        self.config = config
        self.path = path
        self.spec = load_spec(path)
        self._doc: dict | None = None

    def results(self) -> dict:
        if self._doc is None:
            self._doc = _validate(self.config, self.spec)
        return self._doc


# -- pytest-xdist: the controller simulates, the workers read its results -------------------------
#
# Under ``-n N`` the controller validates every document once, before the workers start, and
# hands each worker the path of a JSON file with the results documents; the workers collect the
# items as usual but never simulate. The controller prints the summary and writes --vd-json and
# --vd-report. A document that does not load is left to the workers, which report it as a
# collection error as without xdist.


def _is_controller(config) -> bool:
    return config.pluginmanager.hasplugin("dsession") and not hasattr(config, "workerinput")


def _controller_results(config, path: Path) -> dict | None:
    """On an xdist worker: the controller's results document of ``path`` (None elsewhere)."""
    shared = getattr(config, "workerinput", {}).get("vdspec_results")
    if not shared:
        return None
    state = _state(config)
    if state.shared is None:
        import json

        with open(shared, encoding="utf-8") as f:
            state.shared = json.load(f)
    return state.shared.get(str(Path(path).resolve()))


@pytest.hookimpl(tryfirst=True)
def pytest_sessionstart(session):
    config = session.config
    state = _state(config)
    if not _is_controller(config) or not state.specs:
        return
    if config.getoption("collectonly"):
        return  # nothing runs: nothing to simulate
    import json
    import tempfile

    files, docs = [], {}
    for resolved, given in state.specs.items():
        try:
            detached = _Detached(config, given)
            docs[str(resolved)] = detached.results()
        except VdspecError:
            continue  # the workers report it at collection
        files.append(detached)
    state.files = files
    fd, name = tempfile.mkstemp(prefix="vdspec-results-", suffix=".json")
    with open(fd, "w", encoding="utf-8") as f:
        json.dump(docs, f)
    state.shared_path = name


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node):
    path = _state(node.config).shared_path
    if path:
        node.workerinput["vdspec_results"] = path


def pytest_unconfigure(config):
    path = _state(config).shared_path
    if path:
        Path(path).unlink(missing_ok=True)


def pytest_sessionfinish(session, exitstatus):
    config = session.config
    if hasattr(config, "workerinput"):
        return  # xdist worker: the controller writes the files
    state = _state(config)
    files = state.files
    wanted = config.getoption("vd_json") or config.getoption("vd_report")
    try:
        if wanted and not files and config.pluginmanager.hasplugin("dsession"):
            files = state.files = [_Detached(config, p) for p in state.specs.values()]
        for f, path in _targets(config.getoption("vd_json"), files, ".json"):
            from vdspec.results import write_json

            write_json(f.results(), path)
        for f, path in _targets(config.getoption("vd_report"), files, ".html"):
            from vdspec.report import write_html

            write_html(f.results(), path)
    except VdspecError as exc:
        state.output_error = exc
        session.exitstatus = pytest.ExitCode.USAGE_ERROR


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    state = _state(config)
    error = state.output_error
    if error is not None:
        terminalreporter.section("vdspec: output not written", red=True)
        terminalreporter.write_line(str(error))
        return
    files = [f for f in state.files if f._doc is not None]
    for f in files:
        doc = f._doc
        terminalreporter.section(f"vdspec: {doc['project']['name']} ({f.path.name})")
        for r in doc["requirements"]:
            n = len(r.get("warnings") or ())
            terminalreporter.write_line(f"{r['status']:<12} {r['id']:<10} {r['title']}"
                                        + (f" ({n} warning{'s' * (n > 1)})" if n else ""))
        s = doc["summary"]
        terminalreporter.write_line(f"all {s['checks']} checks of the document: {s['passed']} not invalid, "
                                    f"{s['failed']} invalid, {s['errors']} not evaluated, "
                                    f"{s.get('with_warnings', 0)} with warnings")
    for opt, label in (("vd_json", "results JSON"), ("vd_report", "report")):
        for _, path in _targets(config.getoption(opt), state.files,
                                ".json" if opt == "vd_json" else ".html"):
            terminalreporter.write_line(f"vdspec {label}: {path}")
