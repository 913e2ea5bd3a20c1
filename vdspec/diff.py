"""What moved between two results documents (``vdspec diff OLD.json NEW.json``).

A team changes its tyre model, its data or its requirements and wants to know which verdicts
moved. Both documents are results JSON (docs/results-schema.md); checks are matched by their
``node`` (maneuver::criterion::signal::comparison), requirements by id. The comparison lists

* verdict changes per check, each *worse* or *better* by the rank ``PASS = N/A < FAIL < ERROR``
  (an ERROR is worse than a FAIL: the check is no longer evaluated at all); requirement status
  changes by ``PASS = WAIVED = N/A < FAIL < NOT COVERED = ERROR``;
* numbers that moved: the simulated value, the experimental value or the margin of a check
  present in both moved by more than ``threshold`` (default 5 %, the borderline share) of the
  check's accepted width (``bounds.upper - bounds.lower``; for an EDZ check the band width at
  its judged sample, ``margin.value / margin.share``), verdict changed or not;
* checks and requirements added or removed; a requirement whose title or text changed;
* provenance: the spec's, model's and data files' content hashes, the model parameters, the
  vdspec and library versions.

Either side may be a reviewed baseline (``<spec>.baseline.json``, vdspec.baseline): its accepted
verdicts compare with a run's (it has no numbers and records only the document's hash).

``worse`` is True when any check or requirement got worse: the CLI exits 1 then.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from vdspec.baseline import SCHEMA as BASELINE_SCHEMA
from vdspec.errors import Location, Problem, SpecError

CHECK_RANK = {"PASS": 0, "N/A": 0, "FAIL": 1, "ERROR": 2}
REQUIREMENT_RANK = {"PASS": 0, "WAIVED": 0, "N/A": 0, "FAIL": 1, "NOT COVERED": 2, "ERROR": 2}
THRESHOLD = 0.05  # share of the accepted width beyond which a number counts as moved
RESULTS_SCHEMA = "vdspec-results/"


def load_results(path: str | Path) -> dict:
    """A results document, or a ``SpecError`` naming the file and what is wrong with it."""
    display = str(path)
    hint = "give the results JSON that vdspec run writes (--json, default reports/<spec>.json)"
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError([Problem(Location(display), "no such file", hint)]) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SpecError([Problem(Location(display), f"cannot read the file: {exc}", hint)]) from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise SpecError([Problem(Location(display, exc.lineno, exc.colno), f"not JSON: {exc.msg}", hint)]) from None
    if isinstance(doc, dict) and doc.get("schema") == BASELINE_SCHEMA:
        return _from_baseline(doc)
    if not isinstance(doc, dict) or not str(doc.get("schema", "")).startswith(RESULTS_SCHEMA):
        got = doc.get("schema") if isinstance(doc, dict) else type(doc).__name__
        raise SpecError([Problem(Location(display), f"not a vdspec results document (schema {got!r}, expected "
                                                    f"'{RESULTS_SCHEMA}1' or a baseline)", hint)])
    return doc


def _from_baseline(doc: dict) -> dict:
    """A reviewed baseline (vdspec.baseline) as a results document with verdicts only: the
    accepted verdicts compare with a new run's (no numbers, so nothing counts as moved)."""
    checks = [{"node": node, "verdict": (c or {}).get("verdict"), "criterion": node.split("::")[1] if "::" in node
               else "", "criterion_stamp": (c or {}).get("criterion_stamp")}
              for node, c in (doc.get("checks") or {}).items()]
    return {"schema": RESULTS_SCHEMA + "1", "spec": doc.get("spec") or {},
            "provenance": {"spec": {"sha256": (doc.get("spec") or {}).get("sha256")}},
            "requirements": [{"id": rid, "status": (r or {}).get("status")}
                             for rid, r in (doc.get("requirements") or {}).items()],
            "maneuvers": [{"id": "", "checks": checks}], "baseline_file": True}


def _checks(doc: dict) -> dict[str, dict]:
    return {c["node"]: c for m in doc.get("maneuvers") or [] for c in m.get("checks") or [] if "node" in c}


def _number(value: Any) -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return None
    return float(value)


def accepted_width(check: dict) -> float | None:
    """The check's accepted width: ``bounds.upper - bounds.lower``, or an EDZ check's band width
    at its judged sample (``margin.value / margin.share``); None when not known."""
    bounds = check.get("bounds") or {}
    lo, hi = _number(bounds.get("lower")), _number(bounds.get("upper"))
    if lo is not None and hi is not None:
        return hi - lo
    margin = check.get("margin") or {}
    value, share = _number(margin.get("value")), _number(margin.get("share"))
    if value is not None and share:
        return abs(value / share)
    return None


def _moved(old: dict, new: dict, threshold: float) -> list[dict]:
    """The numbers of a check that moved beyond ``threshold`` of its accepted width."""
    width = accepted_width(new) or accepted_width(old)
    out = []
    for name, get in (("simulation", lambda c: (c.get("simulation") or {}).get("value")),
                      ("experiment", lambda c: (c.get("experiment") or {}).get("value")),
                      ("margin", lambda c: (c.get("margin") or {}).get("value"))):
        a, b = _number(get(old)), _number(get(new))
        if a is None or b is None or a == b:
            continue
        share = abs(b - a) / width if width else None
        if (share is None and width == 0.0) or (share is not None and share > threshold):
            out.append({"quantity": name, "old": a, "new": b, "delta": b - a, "share": share})
    return out


def _provenance(old: dict, new: dict) -> list[dict]:
    """What the two runs were made from, where it differs: ``{what, old, new}``."""
    po, pn = old.get("provenance") or {}, new.get("provenance") or {}
    out: list[dict] = []

    def note(what: str, a: Any, b: Any) -> None:
        if a != b:
            out.append({"what": what, "old": a, "new": b})

    note("spec content (sha256)", (po.get("spec") or {}).get("sha256"), (pn.get("spec") or {}).get("sha256"))
    if old.get("baseline_file") or new.get("baseline_file"):  # a baseline records the document only
        return out
    note("vdspec version", po.get("vdspec_version"), pn.get("vdspec_version"))
    mo, mn = po.get("model") or {}, pn.get("model") or {}
    for key in ("kind", "path", "sha256", "interface"):
        note(f"model {key}", mo.get(key), mn.get(key))
    qo, qn = mo.get("parameters") or {}, mn.get("parameters") or {}
    for name in sorted(set(qo) | set(qn)):
        note(f"model parameter {name}", qo.get(name), qn.get(name))
    do = {d.get("path"): d.get("sha256") for d in po.get("data") or []}
    dn = {d.get("path"): d.get("sha256") for d in pn.get("data") or []}
    for path in sorted(set(do) | set(dn), key=str):
        if path not in dn:
            note(f"data {path}", "present", "removed")
        elif path not in do:
            note(f"data {path}", "absent", "added")
        else:
            note(f"data {path} (sha256)", do[path], dn[path])
    lo, ln = po.get("libraries") or {}, pn.get("libraries") or {}
    for name in sorted(set(lo) | set(ln)):
        note(f"library {name}", lo.get(name), ln.get(name))
    return out


def compare(old: dict, new: dict, threshold: float = THRESHOLD) -> dict:
    """The differences between two results documents (module doc), as a JSON-ready dict."""
    co, cn = _checks(old), _checks(new)
    changed, moved = [], []
    for node in [n for n in cn if n in co]:
        a, b = co[node], cn[node]
        va, vb = a.get("verdict"), b.get("verdict")
        numbers = _moved(a, b, threshold)
        entry = {"node": node, "old": va, "new": vb, "verifies": b.get("verifies") or [], "unit": b.get("unit"),
                 "message": b.get("message") or "", "numbers": numbers}
        if va != vb:
            ra, rb = CHECK_RANK.get(str(va), 2), CHECK_RANK.get(str(vb), 2)
            entry["direction"] = "worse" if rb > ra else "better" if rb < ra else "changed"
            changed.append(entry)
        elif numbers:
            moved.append(entry)
    ro = {r["id"]: r for r in old.get("requirements") or [] if "id" in r}
    rn = {r["id"]: r for r in new.get("requirements") or [] if "id" in r}
    requirements = []
    for rid in [r for r in rn if r in ro]:
        a, b = ro[rid], rn[rid]
        edits = [k for k in ("title", "text") if k in a and k in b and a[k] != b[k]]
        if a.get("status") != b.get("status") or edits:
            ra, rb = REQUIREMENT_RANK.get(a.get("status"), 2), REQUIREMENT_RANK.get(b.get("status"), 2)
            requirements.append({"id": rid, "old": a.get("status"), "new": b.get("status"), "edited": edits,
                                 "title": b.get("title") or "",
                                 "direction": "worse" if rb > ra else "better" if rb < ra else "changed"})
    worse = any(c["direction"] == "worse" for c in changed) or any(r["direction"] == "worse" for r in requirements)
    return {
        "threshold": threshold,
        "old": {"spec": (old.get("spec") or {}).get("path"), "summary": old.get("summary")},
        "new": {"spec": (new.get("spec") or {}).get("path"), "summary": new.get("summary")},
        "checks": {"changed": changed, "moved": moved,
                   "added": [{"node": n, "verdict": cn[n].get("verdict")} for n in cn if n not in co],
                   "removed": [{"node": n, "verdict": co[n].get("verdict")} for n in co if n not in cn]},
        "requirements": {"changed": requirements,
                         "added": [{"id": r, "status": rn[r].get("status")} for r in rn if r not in ro],
                         "removed": [{"id": r, "status": ro[r].get("status")} for r in ro if r not in rn]},
        "provenance": _provenance(old, new),
        "worse": worse,
    }


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return "-" if value is None else str(value)


def _numbers_text(entry: dict) -> str:
    unit = f" {entry['unit']}" if entry.get("unit") and entry["unit"] != "1" else ""
    parts = []
    for n in entry["numbers"]:
        share = f", {100 * n['share']:.3g} % of the accepted width" if n["share"] is not None else ""
        parts.append(f"{n['quantity']} {_fmt(n['old'])} -> {_fmt(n['new'])}{unit} ({n['delta']:+.4g}{share})")
    return "; ".join(parts)


def format_text(diff: dict) -> str:
    """The comparison as the terminal shows it."""
    checks, reqs = diff["checks"], diff["requirements"]
    by = {d: [c for c in checks["changed"] if c["direction"] == d] for d in ("worse", "better", "changed")}
    lines = [f"checks: {len(by['worse'])} worse, {len(by['better'])} better, {len(by['changed'])} changed "
             f"otherwise, {len(checks['moved'])} with numbers moved beyond {100 * diff['threshold']:g} % of the "
             f"accepted width, {len(checks['added'])} added, {len(checks['removed'])} removed"]
    for direction in ("worse", "better", "changed"):
        if by[direction]:
            lines.append(f"{direction}:")
            for c in by[direction]:
                lines.append(f"  {c['old']} -> {c['new']}  {c['node']}")
                if c["numbers"]:
                    lines.append(f"      {_numbers_text(c)}")
                if c["message"] and c["new"] != "PASS":
                    lines.append(f"      {c['message'].splitlines()[0]}")
    if checks["moved"]:
        lines.append("numbers moved (same verdict):")
        for c in checks["moved"]:
            lines.append(f"  {c['new']}  {c['node']}")
            lines.append(f"      {_numbers_text(c)}")
    for key, label in (("added", "added"), ("removed", "removed")):
        if checks[key]:
            lines.append(f"checks {label}:")
            lines.extend(f"  {c['verdict']}  {c['node']}" for c in checks[key])
    if reqs["changed"] or reqs["added"] or reqs["removed"]:
        lines.append("requirements:")
        for r in reqs["changed"]:
            status = f"{r['old']} -> {r['new']}" if r["old"] != r["new"] else f"{r['new']}"
            edited = f"  ({' and '.join(r['edited'])} edited)" if r["edited"] else ""
            lines.append(f"  {status}  {r['id']}  {r['title']}{edited}")
        lines.extend(f"  added {r['status']}  {r['id']}" for r in reqs["added"])
        lines.extend(f"  removed (was {r['status']})  {r['id']}" for r in reqs["removed"])
    if diff["provenance"]:
        lines.append("provenance:")
        lines.extend(f"  {p['what']}: {_fmt(p['old'])} -> {_fmt(p['new'])}" for p in diff["provenance"])
    lines.append("verdicts got worse" if diff["worse"] else "no verdict got worse")
    return "\n".join(lines) + "\n"


def render_html(diff: dict, old_path: str, new_path: str) -> str:
    """The comparison as a self-contained HTML page (no scripts, no external resources)."""
    import jinja2

    env = jinja2.Environment(loader=jinja2.PackageLoader("vdspec.report", "templates"), autoescape=True,
                             undefined=jinja2.StrictUndefined)
    by = {d: [c for c in diff["checks"]["changed"] if c["direction"] == d] for d in ("worse", "better", "changed")}
    counts = format_text(diff).splitlines()[0]
    return env.get_template("diff.html.j2").render(diff=diff, by=by, counts=counts, old_path=old_path,
                                                   new_path=new_path, numbers=_numbers_text, fmt=_fmt)
