"""The HTML report's section for the double lane change (iso3888-1-double-lane-change, seed 4.5):
metric tables with one column per half / extremum (tables 4.12-4.21), EDZ plots per signal and
half with the MVW boxes of the half's extrema (figs. 4.33-4.36), the runs table, the conditional
validity statement and the one- vs. two-interval comparison (table 4.11, figs. 4.31/4.32).

The documents come from the real pipeline on the synthetic project of
tests/synthetic_lane_change.py (a model with 8 % too much gain, and the true model)."""

from __future__ import annotations

import copy
import math
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
import synthetic_lane_change  # noqa: E402
from test_report import Node, by_id, parse, svgs, visible_text  # noqa: E402

from vdspec.report import html as report_html  # noqa: E402
from vdspec.report import render_html, validate_results  # noqa: E402
from vdspec.results import validate  # noqa: E402
from vdspec.spec import load_spec  # noqa: E402

# the pipeline tests' criteria plus an EDZ check, the overall lag and a peak ratio
CRITERIA = synthetic_lane_change.CRITERIA + """\
  - id: C-EDZ
    verifies: [REQ-2]
    metric: edz
    signals: [yaw_rate]
    allowance: 5 %
  - id: C-OVERALL
    verifies: [REQ-1]
    metric: lag
    signals: [yaw_rate]
    allowance: 0.05 s
  - id: C-PR
    verifies: [REQ-2]
    metric: peak_ratio
    signals: [yaw_rate]
    allowance: 5 %
"""

PARTS = {"half1": "First half", "half2": "Second half", "extremum1": "First extremum",
         "extremum2": "Second extremum", "extremum3": "Third extremum", "extremum4": "Fourth extremum",
         None: "Whole maneuver"}
AOM = ["Average of Experimental Metrics", "Upper Bound", "Lower Bound", "Average of Simulation Metrics",
       "Error Percentage", "Absolute Error", "Result"]
MOA = ["Metrics of Average Experiment", "Metrics of Average Simulation", "Error Percentage",
       "Absolute Error", "Result"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("lc_runs")
    synthetic_lane_change.write_runs(folder)
    return folder


@pytest.fixture(scope="module")
def doc(tmp_path_factory, runs) -> dict:
    """The wrong model (8 % high gain) with the interval comparison."""
    spec = synthetic_lane_change.make_project(
        tmp_path_factory.mktemp("lc_wrong") / "p", runs_from=runs, model_params={"gain": 1.08},
        criteria=CRITERIA, analysis="analysis: {compare_intervals: true}\n")
    d = validate(load_spec(spec))
    assert d["maneuvers"][0]["error"] is None
    assert "intervals" in d["maneuvers"][0]
    return d


@pytest.fixture(scope="module")
def doc_true(tmp_path_factory, runs) -> dict:
    """The true model, without the interval comparison."""
    spec = synthetic_lane_change.make_project(tmp_path_factory.mktemp("lc_true") / "p", runs_from=runs,
                                              criteria=CRITERIA)
    d = validate(load_spec(spec))
    assert d["maneuvers"][0]["error"] is None
    return d


@pytest.fixture(scope="module")
def page(doc) -> str:
    return render_html(doc)


@pytest.fixture(scope="module")
def tree(page):
    return parse(page)


def _elements(node: Node) -> list[Node]:
    return [c for c in node.children if isinstance(c, Node)]


def _lc_tables(tree) -> list[Node]:
    return [n for n in tree.root.iter() if n.tag == "table" and n.attrs.get("class") == "metric lc"]


def _row_labels(table: Node) -> list[str]:
    return [_elements(tr)[0].text() for tr in table.iter() if tr.tag == "tr" and tr.parent.tag == "tbody"]


def _maneuver(d: dict) -> dict:
    return d["maneuvers"][0]


# --------------------------------------------------------------------------- structure


def test_documents_follow_the_schema(doc, doc_true):
    assert validate_results(doc) == []
    assert validate_results(doc_true) == []


def test_html_is_well_formed_ids_unique_links_resolve(page, tree):
    assert page.startswith("<!DOCTYPE html>")
    assert tree.errors == []
    ids = [n.attrs["id"] for n in tree.root.iter() if "id" in n.attrs]
    assert len(ids) == len(set(ids))
    targets = {n.attrs["href"][1:] for n in tree.root.iter()
               if n.tag == "a" and n.attrs.get("href", "").startswith("#")}
    assert targets and targets <= set(ids)
    for s in svgs(page):
        ET.fromstring(s)
        assert "None" not in s and "nan" not in s.lower()


def test_every_check_appears_with_its_verdict_at_its_anchor(doc, tree):
    text = visible_text(tree)
    ids = by_id(tree)
    checks = _maneuver(doc)["checks"]
    assert {c["verdict"] for c in checks} == {"PASS", "FAIL"}
    for c in checks:
        assert c["node"] in text, c["node"]
        anchor = ids[report_html._Anchors()("check", c["node"])]
        if anchor.tag == "th" and anchor.parent.parent.tag == "thead":  # a part column of a table
            table = anchor.parent.parent.parent
            col = _elements(anchor.parent).index(anchor)
            result = next(tr for tr in table.iter() if tr.tag == "tr" and "result" in tr.attrs.get("class", ""))
            assert c["verdict"] in _elements(result)[col].text(), c["node"]
            assert anchor.text() == PARTS[c["part"]]
        else:  # the EDZ checks: their row in the EDZ table
            assert c["comparison"] == "edz"
            assert anchor.tag == "tr" and c["verdict"] in anchor.text()
    # the trace links every check to its anchor
    trace = ids["trace"]
    hrefs = {n.attrs.get("href") for n in trace.iter() if n.tag == "a"}
    for c in checks:
        assert "#" + report_html._Anchors()("check", c["node"]) in hrefs


def test_metric_tables_have_one_column_per_part_in_the_seed_layout(doc, tree):
    checks = [c for c in _maneuver(doc)["checks"] if c["comparison"] != "edz"]
    groups: dict[tuple, list] = {}
    for c in checks:
        groups.setdefault((c["criterion"], c["signal"], c["comparison"]), []).append(c)
    tables = _lc_tables(tree)
    assert len(tables) == len(groups)
    ids = by_id(tree)
    for (crit, signal, comp), cs in groups.items():
        anchors = [ids[report_html._Anchors()("check", c["node"])] for c in cs]
        table = anchors[0].parent.parent.parent
        assert all(a.parent.parent.parent is table for a in anchors)  # ONE table per group
        head = [_elements(tr) for tr in table.iter() if tr.tag == "tr" and tr.parent.tag == "thead"]
        assert len(head) == 2
        assert head[0][1].attrs["colspan"] == str(len(cs))
        assert report_html.signal_title(signal) in head[0][1].text()
        order = sorted(cs, key=lambda c: list(PARTS).index(c["part"]))
        assert [th.text() for th in head[1][1:]] == [PARTS[c["part"]] for c in order]
        labels = _row_labels(table)
        expected = AOM if comp == "average_of_metrics" else MOA
        found = [next(x for x in labels if x.startswith(lbl)) for lbl in expected]
        assert [labels.index(x) for x in found] == sorted(labels.index(x) for x in found)  # in this order
        assert any(x.startswith("Allowance") for x in labels) and any(x.startswith("Accepted Range") for x in labels)
        assert crit in table.text()
    # the seed's part sets
    parts = {tuple(sorted(str(c["part"]) for c in cs)) for cs in groups.values()}
    assert ("half1", "half2") in parts
    assert ("extremum1", "extremum2", "extremum3", "extremum4") in parts
    assert ("None",) in parts  # lag: one column


def test_values_are_in_display_units(doc, page):
    c = next(c for c in _maneuver(doc)["checks"] if c["metric"] == "extremum_value" and c["signal"] == "yaw_rate"
             and c["part"] == "extremum3" and c["comparison"] == "average_of_metrics")
    shown = report_html.fmt_num(c["experiment"]["value"], 180.0 / math.pi)
    assert shown != report_html.fmt_num(c["experiment"]["value"])
    assert f'<td class="num">{shown}</td>' in page
    assert "in deg/s</th>" in page
    lag = next(c for c in _maneuver(doc)["checks"] if c["metric"] == "half_lag")
    assert f'<td class="num">{report_html.fmt_num(lag["experiment"]["value"])}</td>' in page


# --------------------------------------------------------------------------- figures


def _figures(tree) -> list[Node]:
    return [n for n in tree.root.iter() if n.tag == "figure" and "lcfig" in n.attrs.get("class", "")]


def _main_svg(fig: Node) -> Node:
    main = next(n for n in fig.iter() if n.attrs.get("class") == "main")
    return next(n for n in main.iter() if n.tag == "svg")


def test_two_edz_plots_per_signal_and_half_with_mvw_boxes(doc, tree):
    m = _maneuver(doc)
    figs = _figures(tree)
    outputs = [s for s in m["mvw"]]
    assert sorted(outputs) == ["lateral_acceleration", "yaw_rate"]
    assert len(figs) == 2 * (len(outputs) + 1)  # per half: steering + each output
    seen = {(f.attrs["data-signal"], f.attrs["data-part"]) for f in figs}
    assert seen == {(s, h) for s in outputs + ["steering_wheel_angle"] for h in ("half1", "half2")}
    for f in figs:
        s, part = f.attrs["data-signal"], f.attrs["data-part"]
        main = _main_svg(f)
        mvw = [n for n in main.iter() if n.tag == "rect" and "mvw" in n.attrs.get("class", "").split()]
        if s == "steering_wheel_angle":
            assert mvw == []
            assert "simulation mean" not in main.text()
        else:
            assert len(mvw) == 2  # the two extrema of this half
            # and, dashed, each window widened by the criteria's allowances
            accepted = [n for n in main.iter() if n.tag == "rect"
                        and "mvw-accepted" in n.attrs.get("class", "").split()]
            assert len(accepted) == 2 and all(n.attrs.get("stroke-dasharray") for n in accepted)
            tags = {n.text() for n in main.iter() if n.tag == "text"}
            first = 1 if part == "half1" else 3
            assert {f"E{first}", f"E{first + 1}"} <= tags
            assert "simulation extrema" in main.text()
            details = [n for n in f.iter() if n.tag == "svg"][1:]
            assert len(details) == 2  # one zoom per MVW
        assert any(n.attrs.get("class") == "vmark" for n in main.iter())  # the split
        assert "split" in main.text()
        assert "half" in main.text()  # the axis: time from the half's reference point


def test_captions_give_the_edz_verdict_or_say_there_is_none(doc, tree):
    m = _maneuver(doc)
    edz = {(c["signal"], c["part"]): c for c in m["checks"] if c["comparison"] == "edz"}
    assert set(edz) == {("yaw_rate", "half1"), ("yaw_rate", "half2")}
    for f in _figures(tree):
        key = (f.attrs["data-signal"], f.attrs["data-part"])
        cap = next(n for n in f.iter() if n.tag == "figcaption")
        text = cap.text()
        if key in edz:
            c = edz[key]
            links = [n.attrs["href"] for n in cap.iter() if n.tag == "a"]
            assert "#" + report_html._Anchors()("check", c["node"]) in links
            assert c["verdict"] in text and "without a verdict" not in text
        else:
            assert "Drawn without a verdict" in text and "not subject to any validity criterion" in text


# --------------------------------------------------------------------------- runs, validity, intervals


def test_runs_table_lists_the_points_of_every_run(doc, tree):
    m = _maneuver(doc)
    table = next(n for n in tree.root.iter() if n.tag == "table" and "lcruns" in n.attrs.get("class", ""))
    head = table.text()
    for word in ("entry level A in deg", "E1", "E2", "E3", "E4", "middle shape", "split", "references", "r1", "r2"):
        assert word in head
    rows = [tr for tr in table.iter() if tr.tag == "tr" and tr.parent.tag == "tbody"]
    assert len(rows) == len(m["runs"])
    k = 180.0 / math.pi
    for tr, r in zip(rows, m["runs"], strict=True):
        p = r["points"]
        cells = [n.text() for n in _elements(tr)]
        assert r["name"] in cells[1]
        assert report_html.fmt_num(p["entry_level"], k) == cells[2]
        for j in range(4):
            assert report_html.fmt_num(p["extrema_t"][j]) in cells
            assert report_html.fmt_num(p["extrema_value"][j], k) in cells
        assert p["middle_shape"] in cells
        assert any(c.startswith(report_html.fmt_num(p["split"])) for c in cells)
        for x in p["references"]:
            assert report_html.fmt_num(x) in cells


def test_validity_statement_of_the_wrong_model(doc, tree):
    vr = _maneuver(doc)["validity_range"]
    box = next(n for n in tree.root.iter() if n.attrs.get("class") == "validity")
    text = box.text()
    assert "Conditional validity range" in text
    for s, v in vr.items():
        assert report_html.signal_title(s) in text
        assert v["up_to"] is None and v["failed"]  # 8 % too much gain: every extremum fails
    assert "no extremum passes its value checks" in text
    assert "extrema failing: extremum 1" in text
    e3 = vr["yaw_rate"]["failed"][2]
    k = 180.0 / math.pi
    assert (f"extremum 3 (simulated |value| {report_html.fmt_num(e3['magnitude'], k)} deg/s, "
            f"measured {report_html.fmt_num(e3['experiment'], k)} deg/s)") in text
    # near the top of the maneuver section: before the runs and the tables
    page_text = visible_text(tree)
    assert page_text.index("Conditional validity range") < page_text.index("Metric tables")


def test_validity_statement_of_the_true_model(doc_true):
    vr = _maneuver(doc_true)["validity_range"]
    tree = parse(render_html(doc_true))
    text = next(n for n in tree.root.iter() if n.attrs.get("class") == "validity").text()
    y = vr["yaw_rate"]
    assert y["up_to"] is not None
    shown = report_html.fmt_num(abs(y["up_to"]), 180.0 / math.pi)
    assert f"Yaw rate: not invalid up to {shown} deg/s, extremum {y['extremum'][-1]}" in text
    if not y["failed"]:
        assert "no extremum fails" in text


def test_interval_table_and_plots_only_with_intervals(doc, doc_true, page, tree):
    iv = _maneuver(doc)["intervals"]
    table = next(n for n in tree.root.iter() if n.tag == "table" and "intervals" in n.attrs.get("class", ""))
    head = [[th.text() for th in _elements(tr)] for tr in table.iter() if tr.tag == "tr" and tr.parent.tag == "thead"]
    assert head[0][1:] == ["Third extremum", "Fourth extremum"]
    assert head[1] == ["One interval", "Two intervals", "One interval", "Two intervals"]
    rows = [[n.text() for n in _elements(tr)] for tr in table.iter() if tr.tag == "tr" and tr.parent.tag == "tbody"]
    assert rows[0][0] == "Time in s" and rows[1][0] == "Amplitude in deg"
    assert rows[0][1:] == [report_html.fmt_num(iv[k][f"extremum_{e}"]["t"])
                           for e in (3, 4) for k in ("one_interval", "two_intervals")]
    assert rows[1][1:] == [report_html.fmt_num(iv[k][f"extremum_{e}"]["value"], 180.0 / math.pi)
                           for e in (3, 4) for k in ("one_interval", "two_intervals")]
    plots = [s for s in svgs(page) if 'id="plot-DLC-intervals-' in s]
    assert len(plots) == 3  # runs + average, one and two intervals; both averages
    runs = len(iv["one_interval"]["runs"])
    one = next(s for s in plots if 'id="plot-DLC-intervals-one_interval"' in s)
    assert one.count('stroke-width="0.8"') >= runs  # the thin aligned runs
    # without `intervals` in the document: no table, no plots
    for d in (doc_true, _without_intervals(doc)):
        assert "intervals" not in _maneuver(d)
        html = render_html(d)
        assert "One interval vs. two intervals" not in html and "plot-DLC-intervals" not in html
        assert 'class="metric intervals"' not in html


def _without_intervals(d: dict) -> dict:
    d = copy.deepcopy(d)
    del d["maneuvers"][0]["intervals"]
    return d


def test_rendering_is_deterministic(doc, page):
    assert render_html(doc) == page
    assert render_html(copy.deepcopy(doc)) == page


def test_an_unanalysable_lane_change_falls_back_to_the_error_box(doc):
    d = copy.deepcopy(doc)
    m = d["maneuvers"][0]
    m["error"] = "could not find the extrema"
    for c in m["checks"]:
        c["verdict"], c["message"] = "ERROR", m["error"]
    html = render_html(d)
    assert parse(html).errors == []
    assert "This maneuver could not be analysed" in html
    assert 'class="metric lc"' not in html and "lcfig" not in html
    assert len(re.findall(r'<tr id="check-DLC', html)) == len(m["checks"])
