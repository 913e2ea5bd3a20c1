"""The HTML report: rendered from the results document only (docs/report.md).

The fixture tests/fixtures/results_example.json is written by make_results_example.py.
"""

from __future__ import annotations

import copy
import json
import os
import re
import xml.etree.ElementTree as ET
from html.parser import HTMLParser
from pathlib import Path

import pytest

from vdspec.errors import VdspecError
from vdspec.files import OutputError
from vdspec.report import html as report_html
from vdspec.report import render_html, rollup, svg, validate_results, write_html

FIXTURE = Path(__file__).parent / "fixtures" / "results_example.json"

VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track", "wbr"}


# --------------------------------------------------------------------------- helpers


class Node:
    def __init__(self, tag: str, attrs: dict, parent: Node | None):
        self.tag, self.attrs, self.parent = tag, attrs, parent
        self.children: list[Node | str] = []

    def text(self) -> str:
        return "".join(c if isinstance(c, str) else c.text() for c in self.children)

    def iter(self):
        yield self
        for c in self.children:
            if isinstance(c, Node):
                yield from c.iter()


class TreeParser(HTMLParser):
    """Builds a tree and insists on explicit, balanced end tags (void elements excepted)."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.root = Node("#root", {}, None)
        self.cur = self.root
        self.errors: list[str] = []
        self.decl: list[str] = []

    def handle_decl(self, decl):
        self.decl.append(decl)

    def handle_starttag(self, tag, attrs):
        node = Node(tag, dict(attrs), self.cur)
        self.cur.children.append(node)
        if tag not in VOID:
            self.cur = node

    def handle_startendtag(self, tag, attrs):
        self.cur.children.append(Node(tag, dict(attrs), self.cur))

    def handle_endtag(self, tag):
        if tag in VOID:
            self.errors.append(f"end tag for void element </{tag}>")
            return
        if self.cur.tag != tag:
            self.errors.append(f"</{tag}> closes <{self.cur.tag}> at {self.getpos()}")
            # recover: pop to the matching element if any
            n = self.cur
            while n is not None and n.tag != tag:
                n = n.parent
            if n is not None and n.parent is not None:
                self.cur = n.parent
            return
        self.cur = self.cur.parent  # type: ignore[assignment]

    def handle_data(self, data):
        self.cur.children.append(data)


def parse(html: str) -> TreeParser:
    p = TreeParser()
    p.feed(html)
    p.close()
    if p.cur is not p.root:
        p.errors.append(f"unclosed <{p.cur.tag}>")
    return p


def by_id(tree: TreeParser) -> dict[str, Node]:
    return {n.attrs["id"]: n for n in tree.root.iter() if "id" in n.attrs}


def visible_text(tree: TreeParser) -> str:
    """Text of the page without <style>/<script> content."""
    out: list[str] = []

    def walk(n: Node):
        if n.tag in ("style", "script"):
            return
        for c in n.children:
            out.append(c) if isinstance(c, str) else walk(c)

    walk(tree.root)
    return "".join(out)


def svgs(html: str) -> list[str]:
    return re.findall(r"<svg\b.*?</svg>", html, flags=re.S)


def all_checks(doc):
    return [c for m in doc["maneuvers"] for c in m["checks"]]


@pytest.fixture(scope="module")
def doc() -> dict:
    return json.loads(FIXTURE.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def page(doc) -> str:
    return render_html(doc)


@pytest.fixture(scope="module")
def tree(page) -> TreeParser:
    return parse(page)


# --------------------------------------------------------------------------- the fixture


def test_fixture_follows_the_schema(doc):
    assert validate_results(doc) == []
    checks = all_checks(doc)
    assert len(doc["maneuvers"][0]["runs"]) == 12
    assert len(doc["maneuvers"][0]["series"]["t"]) >= 480
    assert {c["verdict"] for c in checks} == {"PASS", "FAIL", "ERROR"}
    assert any(c["verdict"] == "ERROR" and (c["simulation"] or {}).get("value") is None for c in checks)
    assert {r["status"] for r in doc["requirements"]} >= {"FAIL", "NOT COVERED", "WAIVED"}


def test_validate_results_names_the_key_path(doc):
    bad = copy.deepcopy(doc)
    bad["maneuvers"][0]["checks"][0]["verdict"] = "MAYBE"
    bad["maneuvers"][0]["series"]["yaw_rate"]["simulation_mean"].pop()
    del bad["project"]["confidence"]
    problems = validate_results(bad)
    assert any(p.startswith("maneuvers[0].checks[0].verdict: expected one of PASS") for p in problems)
    assert any("maneuvers[0].series.yaw_rate.simulation_mean: expected 500 values" in p for p in problems)
    assert any("project: missing key 'confidence'" in p for p in problems)


# --------------------------------------------------------------------------- structure


def test_html_is_well_formed(page, tree):
    assert page.startswith("<!DOCTYPE html>")
    assert tree.errors == []
    assert [n.tag for n in tree.root.children if isinstance(n, Node)] == ["html"]


def test_ids_are_unique_and_every_internal_link_resolves(tree):
    ids = [n.attrs["id"] for n in tree.root.iter() if "id" in n.attrs]
    assert len(ids) == len(set(ids))
    targets = [n.attrs["href"][1:] for n in tree.root.iter()
               if n.tag == "a" and n.attrs.get("href", "").startswith("#")]
    assert targets
    missing = sorted(set(targets) - set(ids))
    assert missing == []


def test_every_requirement_check_and_verdict_appears(doc, tree):
    text = visible_text(tree)
    ids = by_id(tree)
    for r in doc["requirements"]:
        assert r["id"] in text
        row = ids["req-" + r["id"]]
        assert r["status"] in row.text()
        if r["waived"]:
            assert r["waived"] in row.text()
    for c in all_checks(doc):
        assert c["node"] in text, c["node"]
    # every check has an anchor (its column / row in the maneuver section) carrying its verdict
    for c in all_checks(doc):
        anchor = ids[report_html._Anchors()("check", c["node"])]
        if anchor.tag == "th" and anchor.parent.parent.tag == "thead":  # a metric-table column
            table = anchor.parent.parent.parent
            head = [n for n in anchor.parent.children if isinstance(n, Node)]
            col = head.index(anchor)
            result = [tr for tr in table.iter() if tr.tag == "tr" and "result" in tr.attrs.get("class", "")][0]
            cells = [n for n in result.children if isinstance(n, Node)]
            assert c["verdict"] in cells[col].text()
        else:  # an EDZ summary row
            assert c["verdict"] in anchor.text()
    assert "not invalid" in text and "invalid" in text


def test_trace_links_requirements_and_checks(doc, tree):
    trace = by_id(tree)["trace"]
    hrefs = {n.attrs.get("href") for n in trace.iter() if n.tag == "a"}
    for r in doc["requirements"]:
        assert "#req-" + r["id"] in hrefs
    for c in all_checks(doc):
        assert "#" + report_html._Anchors()("check", c["node"]) in hrefs
    text = trace.text()
    assert "NOT COVERED" in text and "WAIVED" in text


def test_trace_lists_each_requirements_tests_once_with_criterion_and_verdict(doc, tree):
    """requirement -> criterion -> test -> verdict; the numbers and messages stay in the maneuver
    sections (the check index, the metric tables), and the requirements table links here."""
    ids = by_id(tree)
    trace = ids["trace"]
    rows = [n for n in trace.iter() if n.tag == "tr" and n.attrs.get("data-kind") == "trace"]
    checks = {c["node"]: c for c in all_checks(doc)}
    tested = [n for r in doc["requirements"] for n in r["checks"]]
    assert len(rows) == len(tested) + sum(not r["checks"] for r in doc["requirements"])
    for row, node in zip([r for r in rows if "data-key" not in r.attrs], tested, strict=True):
        crit, test, verdict = (n for n in row.children if isinstance(n, Node))
        c = checks[node]
        assert crit.text() == c["criterion"] and crit.children[0].attrs["href"] == "#crit-" + c["criterion"]
        assert test.text() == node and verdict.text() == c["verdict"]
        assert row.attrs["data-v"].split()[0] == c["verdict"].lower().replace("/", "")
        if c.get("message"):
            assert c["message"] not in trace.text()
    for r in doc["requirements"]:  # the requirement's heading row in the trace, linked from its full row
        head = ids[report_html.anchor_base("trace", r["id"])]
        assert head.tag == "th" and r["id"] in head.text() and r["status"] in head.text()
        links = {n.attrs.get("href") for n in ids["req-" + r["id"]].iter() if n.tag == "a"}
        assert ("#" + head.attrs["id"] in links) == bool(r["checks"])
    # no rowspans: the filter hides test rows without breaking the table
    assert not [n for n in trace.iter() if "rowspan" in n.attrs]


def test_metric_tables_follow_the_seed_layout(tree):
    rows = []
    for table in (n for n in tree.root.iter() if n.tag == "table" and "metric" in n.attrs.get("class", "")):
        rows.append([tr.children[0].text() for tr in table.iter() if tr.tag == "tr" and isinstance(tr.children[0], Node)
                     and tr.children[0].tag == "th" and tr.parent.tag == "tbody"])
    aom = next(r for r in rows if r[0] == "Average of Experimental Metrics")
    for label in ("Upper Bound", "Lower Bound", "Average of Simulation Metrics", "Error Percentage",
                  "Absolute Error", "Result"):
        assert any(x.startswith(label) for x in aom), label
    moa = next(r for r in rows if r[0] == "Metrics of Average Experiment")
    for label in ("Metrics of Average Simulation", "Error Percentage", "Absolute Error", "Result"):
        assert label in moa


def test_values_are_shown_in_display_units(doc, page):
    peak = next(c for c in all_checks(doc)
                if c["metric"] == "peak_value" and c["signal"] == "yaw_rate"
                and c["comparison"] == "average_of_metrics")
    shown = report_html.fmt_num(peak["experiment"]["value"], 180.0 / 3.141592653589793)
    assert shown != report_html.fmt_num(peak["experiment"]["value"])
    assert f">{shown}<" in page
    assert "Peak value in deg/s" in page


# --------------------------------------------------------------------------- self-contained, escaped


def test_no_external_resources(page):
    assert not re.search(r"""(?:src|href|xlink:href|action)\s*=\s*["']?\s*(?:https?:|//|ftp:)""", page, re.I)
    assert not re.search(r"url\(\s*['\"]?\s*(?:https?:|//)", page, re.I)
    assert "@import" not in page
    assert not re.search(r"<(?:link|img|iframe|object|embed)\b", page, re.I)
    assert not re.search(r"<script\b[^>]*\bsrc=", page, re.I)


def test_autoescaping(doc):
    evil = copy.deepcopy(doc)
    evil["requirements"][0]["title"] = "<script>alert(1)</script>"
    evil["project"]["name"] = 'A & B <b>"bold"</b>'
    evil["maneuvers"][0]["checks"][0]["message"] = "<img src=x onerror=alert(2)>"
    page = render_html(evil)
    assert "<script>alert(1)</script>" not in page
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in page
    assert "<b>&quot;bold&quot;</b>" not in page and "<b>\"bold\"</b>" not in page
    assert "A &amp; B &lt;b&gt;" in page
    assert "<img src=x" not in page
    assert parse(page).errors == []


def test_svg_text_is_escaped():
    out = svg.edz_plot(id="p<1>", title="<script>x</script> & co", quantity="Yaw <rate>", display_unit="deg/s",
                       display_scale=1.0, t=[0.0, 1.0], mean=[0.0, 1.0], lower=[-0.1, 0.9], upper=[0.1, 1.1])
    root = ET.fromstring(out)
    ns = "{http://www.w3.org/2000/svg}"
    assert root.find(f"{ns}title").text == "<script>x</script> & co"
    assert "<script>" not in out


# --------------------------------------------------------------------------- determinism and writing


def test_rendering_is_deterministic(doc, page):
    assert render_html(copy.deepcopy(doc)) == page
    assert render_html(json.loads(json.dumps(doc))) == page


def test_write_html_creates_parents_and_leaves_no_temp_files(doc, page, tmp_path):
    target = tmp_path / "a" / "b" / "report.html"
    assert write_html(doc, target) == target
    assert target.read_text(encoding="utf-8") == page
    assert sorted(p.name for p in target.parent.iterdir()) == ["report.html"]
    write_html(doc, target)  # overwriting works too
    assert sorted(p.name for p in target.parent.iterdir()) == ["report.html"]


def test_failed_render_leaves_the_previous_report_untouched(doc, tmp_path):
    target = tmp_path / "report.html"
    target.write_text("previous report", encoding="utf-8")
    bad = copy.deepcopy(doc)
    bad["schema"] = "something-else/9"
    with pytest.raises(VdspecError, match="schema"):
        write_html(bad, target)
    assert target.read_text(encoding="utf-8") == "previous report"
    assert [p.name for p in tmp_path.iterdir()] == ["report.html"]


def test_render_exception_inside_the_view_leaves_the_previous_report(doc, tmp_path, monkeypatch):
    target = tmp_path / "report.html"
    target.write_text("previous report", encoding="utf-8")

    def boom(*a, **k):
        raise RuntimeError("bug while drawing")

    monkeypatch.setattr(svg, "edz_plot", boom)
    with pytest.raises(RuntimeError):
        write_html(doc, target)
    assert target.read_text(encoding="utf-8") == "previous report"
    assert [p.name for p in tmp_path.iterdir()] == ["report.html"]


def test_failed_write_removes_the_temp_file(doc, tmp_path, monkeypatch):
    target = tmp_path / "report.html"
    target.write_text("previous report", encoding="utf-8")

    def fail(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OutputError, match="cannot write the HTML report to .*report.html: disk full"):
        write_html(doc, target)
    assert target.read_text(encoding="utf-8") == "previous report"
    assert [p.name for p in tmp_path.iterdir()] == ["report.html"]


# --------------------------------------------------------------------------- SVG


def test_every_svg_is_well_formed_xml_with_title_and_desc(doc, page):
    found = svgs(page)
    series = [s for s in doc["maneuvers"][0]["series"] if s != "t"]
    # one EDZ plot per signal, plus an MVW detail for every signal with a window
    assert len(found) == len(series) + len(doc["maneuvers"][0]["mvw"])
    ns = "{http://www.w3.org/2000/svg}"
    for s in found:
        root = ET.fromstring(s)
        assert root.tag == f"{ns}svg"
        assert root.find(f"{ns}title").text
        assert root.find(f"{ns}desc").text
        assert root.get("role") == "img"
        assert "None" not in s and "nan" not in s.lower()


def test_edz_plot_has_band_lines_window_box_and_excursions(page):
    yaw = next(s for s in svgs(page) if 'id="plot-STEP-70-yaw_rate"' in s)
    assert 'class="band"' in yaw  # the shaded CI polygon
    assert 'stroke-dasharray="6 4"' in yaw  # experimental mean, dashed
    assert 'stroke="#D55E00"' in yaw  # simulation mean, solid vermillion
    assert 'class="span"' in yaw  # the exclusion window
    assert 'class="box"' in yaw  # the MVW
    assert "<polygon points=" in yaw  # the simulation peak diamond
    assert 'class="rug"' in yaw  # samples outside the band: a strip along the bottom, not dots on the line
    swa = next(s for s in svgs(page) if 'id="plot-STEP-70-steering_wheel_angle"' in s)
    assert "simulation mean" not in swa


def test_null_gaps_split_lines_and_render_as_dash(doc):
    d = copy.deepcopy(doc)
    m = d["maneuvers"][0]
    ser = m["series"]["yaw_rate"]
    for k in ("experiment_mean", "experiment_lower", "simulation_mean"):
        ser[k][100:110] = [None] * 10
    m["mvw"]["yaw_rate"]["simulation"] = {"t": None, "value": None}
    m["runs"][0]["metrics"]["experiment"]["yaw_rate"]["peak_time"] = None
    m["runs"][0]["reference_time"] = None
    page = render_html(d)
    assert parse(page).errors == []
    yaw = next(s for s in svgs(page) if 'id="plot-STEP-70-yaw_rate"' in s)
    ET.fromstring(yaw)
    assert yaw.count('class="band"') >= 2  # the CI band is split at the gap
    assert yaw.count('class="line"') >= 4  # mean and simulation, each in two pieces
    text = visible_text(parse(page))
    assert not re.search(r"\bNone\b", text)
    assert not re.search(r"\bnan\b", text, re.I)


def test_null_values_render_as_dash(doc, page, tree):
    text = visible_text(tree)
    assert not re.search(r"\bNone\b", text)
    assert not re.search(r"\bnan\b", text, re.I)
    # a metric-table column whose simulation value is null (the simulated yaw rate never settles)
    err = next(c for m in doc["maneuvers"] if not m.get("error") for c in m["checks"]
               if c["comparison"] != "edz" and c["simulation"]["value"] is None)
    ids = by_id(tree)
    anchor = ids[report_html._Anchors()("check", err["node"])]
    table = anchor.parent.parent.parent
    col = [n for n in anchor.parent.children if isinstance(n, Node)].index(anchor)
    sim_row = next(tr for tr in table.iter() if tr.tag == "tr" and tr.children
                   and isinstance(tr.children[0], Node) and tr.children[0].text() == "Average of Simulation Metrics")
    cells = [n for n in sim_row.children if isinstance(n, Node)]
    assert cells[col].text() == "—"


def test_empty_plot_is_still_valid_svg():
    out = svg.edz_plot(id="empty", title="nothing", quantity="Yaw rate", display_unit="deg/s", display_scale=1.0,
                       t=[0.0, 0.01], mean=[None, None], lower=None, upper=None)
    ET.fromstring(out)
    assert "no data" in out


def test_svg_is_deterministic():
    kw = dict(id="p", title="t", quantity="q", display_unit="m/s^2", display_scale=1.0,
              t=[i * 0.01 for i in range(300)], mean=[(i % 50) / 7 for i in range(300)],
              lower=[(i % 50) / 7 - 0.3 for i in range(300)], upper=[(i % 50) / 7 + 0.3 for i in range(300)],
              simulation=[(i % 45) / 7 for i in range(300)], exclude=[0.5, 1.0], allowance_width=0.1)
    assert svg.edz_plot(**kw) == svg.edz_plot(**kw)


@pytest.mark.parametrize(
    "lo, hi, expected",
    [(0.0, 1.0, [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]), (-1.0, 3.99, [-1.0, 0.0, 1.0, 2.0, 3.0]), (0.0, 40.0, None)],
)
def test_nice_ticks(lo, hi, expected):
    ticks, _ = svg.nice_ticks(lo, hi, 5)
    if expected is not None:
        assert ticks == pytest.approx(expected)
    steps = {round(b - a, 12) for a, b in zip(ticks, ticks[1:], strict=False)}
    assert len(steps) == 1
    mant = next(iter(steps)) / 10 ** __import__("math").floor(__import__("math").log10(next(iter(steps))))
    assert round(mant, 9) in (1, 2, 5)
    assert svg.fmt_tick(-0.0, 1) == "0.0"


# --------------------------------------------------------------------------- formatting, roll-up, robustness


def test_number_formatting():
    f = report_html.fmt_num
    assert f(None) == "—" and f(float("nan")) == "—"
    assert f(0.28214) == "0.2821" and f(5.6667) == "5.667" and f(13.5512) == "13.55"
    assert f(-0.00001) == "-1.000e-05" and f(12) == "12" and f(-1e-9, sig=2) == "-1.0e-09"
    assert f(-0.00004, sig=1) != "-0"
    assert report_html.fmt_percent(1.0612) == "1.06 %"
    assert report_html.fmt_percent(None) == "—"


def test_rollup_worst_verdict_wins():
    assert rollup(["PASS", "PASS"]) == "PASS"
    assert rollup(["PASS", "FAIL"]) == "FAIL"
    assert rollup(["FAIL", "ERROR", "PASS"]) == "ERROR"
    assert rollup([]) == "NOT COVERED"


def test_traceability_problems_are_reported(doc):
    d = copy.deepcopy(doc)
    d["maneuvers"][0]["checks"][0]["verifies"] = []
    d["requirements"][0]["checks"] = d["requirements"][0]["checks"][1:]
    d["requirements"][1]["derived_from"] = ["RE-9"]
    text = visible_text(parse(render_html(d)))
    node = d["maneuvers"][0]["checks"][0]["node"]
    assert f"check {node} verifies no requirement" in text
    assert "requirement REQ-2 is derived from unknown real event RE-9" in text
    assert "requirement REQ-5 is not covered" in text


def test_minimal_and_partial_documents_render():
    minimal = {"schema": "vdspec-results/1"}
    assert parse(render_html(minimal)).errors == []
    partial = {
        "schema": "vdspec-results/1",
        "project": {"name": "p"},
        "requirements": [{"id": "R1", "derived_from": []}],
        "maneuvers": [{"id": "M", "checks": [{"node": "M::C::yaw_rate::edz", "comparison": "edz",
                                                "verdict": "ERROR", "verifies": ["R1"]},
                                               {"node": "M::C::yaw_rate::average_of_metrics",
                                                "comparison": "average_of_metrics", "verifies": ["R1"]}],
                       "series": {"t": [0.0, 0.1], "yaw_rate": {"experiment_mean": [0.0, None]}}}],
    }
    page = render_html(partial)
    tree = parse(page)
    assert tree.errors == []
    assert "ERROR" in visible_text(tree)
    assert not re.search(r"\bNone\b", visible_text(tree))


def test_not_a_results_document():
    with pytest.raises(VdspecError, match="vdspec-results/1"):
        render_html({"vdspec": 1})
    with pytest.raises(VdspecError):
        render_html([])  # type: ignore[arg-type]


def test_a_maneuver_that_could_not_be_analysed_is_shown(doc, tree):
    failed = next(m for m in doc["maneuvers"] if m.get("error"))
    section = by_id(tree)["man-" + failed["id"]]
    text = section.text()
    assert "could not be analysed" in text
    assert failed["error"].splitlines()[0] in text
    assert f"maneuver {failed['id']} could not be analysed" in by_id(tree)["problems"].text()
    assert not [n for n in section.iter() if n.tag == "svg"]


def test_catalog_classification_lists_and_missing_mvw(doc):
    d = copy.deepcopy(doc)
    m = d["maneuvers"][0]
    m["classification"] = {"input": ["open-loop"], "domain": ["time"], "application": ["fundamental"],
                           "response": ["steady-state", "transient"],
                           "performed_by": {"driver": "primary", "robot": "secondary"}}
    m["mvw"]["yaw_rate"] = None
    assert validate_results(d) == []
    page = render_html(d)
    text = visible_text(parse(page))
    assert "steady-state, transient" in text
    assert "driver: primary; robot: secondary" in text
    assert "['" not in text
    yaw = next(s for s in svgs(page) if 'id="plot-STEP-70-yaw_rate"' in s)
    assert 'class="box"' not in yaw
    assert 'id="plot-STEP-70-yaw_rate-detail"' not in page


# -- frequency response (iso7401-sine-sweep) --------------------------------------------------


def test_log_ticks_are_1_2_5_per_decade():
    from vdspec.report.svg import log_ticks

    assert log_ticks(0.2, 2.0) == ([0.2, 0.5, 1.0, 2.0], 1)
    assert log_ticks(0.05, 4.0) == ([0.05, 0.1, 0.2, 0.5, 1.0, 2.0], 2)
    assert log_ticks(0.3, 0.9)[0] == [0.3, 0.5, 0.7]  # less than a decade: more mantissas
    assert log_ticks(0.0, 1.0) == ([], 0)


def test_a_log_axis_places_decades_evenly():
    import re as _re
    import xml.etree.ElementTree as ET

    from vdspec.report import svg as _svg

    plot = _svg.Plot(x=[0.1, 1.0, 10.0], title="t", desc="d", x_label="f", y_label="g", id="p",
                     lines=[_svg.Line("l", [1.0, 2.0, 3.0])], xlog=True)
    text = _svg.render(plot)
    ET.fromstring(text)
    d = _re.findall(r'<path class="line"[^>]*d="([^"]+)"', text)[0]  # M x y l dx dy dx dy
    nums = [float(v) for v in _re.findall(r"-?(?:\d+(?:\.\d*)?|\.\d+)", d)]
    steps = nums[2::2]
    assert len(steps) == 2 and steps[0] == pytest.approx(steps[1], abs=0.11)  # on the 0.1 px grid


def test_report_renders_a_sweep_maneuver(tmp_path):
    import re as _re
    import sys as _sys
    import xml.etree.ElementTree as ET

    _sys.path.insert(0, str(Path(__file__).parent))
    import synthetic_sweep

    from vdspec.report.html import validate_results
    from vdspec.results import validate as _validate
    from vdspec.spec import load_spec as _load

    spec = synthetic_sweep.make_project(tmp_path / "p", model_params={"delay": 0.05})
    doc = _validate(_load(spec))
    assert validate_results(doc) == []
    out = write_html(doc, tmp_path / "report.html")
    html = out.read_text() if hasattr(out, "read_text") else (tmp_path / "report.html").read_text()
    assert "<h3>Frequency response</h3>" in html
    svgs = _re.findall(r"<svg .*?</svg>", html, _re.S)
    # gain + phase + coherence of yaw rate, gain + phase + coherence of lateral acceleration
    assert len(svgs) == 6
    for s in svgs:
        ET.fromstring(s)
    assert sum("frequency in Hz (log)" in s for s in svgs) == 6
    assert ">0.2</text>" in svgs[0] and ">0.5</text>" in svgs[0] and ">1.0</text>" in svgs[0]
    assert "validity limit 0.8" in html  # the phase figure's caption
    assert "phase not invalid up to 0.8" in html
    assert "threshold 0.9" in html
    assert "Metric tables" in html and "Steady-state gain" in html
    assert "effective span in s" in html and "usable band of yaw_rate in Hz" in html
    assert "<td>run01</td><td><code>runs/run01.csv</code></td>" in html
