"""V-model traceability (seed 3.3-3.4): every requirement is verified by at least one test and
every test traces back to at least one requirement. Roll-up: the worst verdict wins."""

from __future__ import annotations

from vdspec.spec.model import Spec

# worst first; N/A (not applicable) only when nothing else is there
_ORDER = ("ERROR", "FAIL", "NOT COVERED", "PASS", "N/A")


def worst(verdicts) -> str:
    verdicts = set(verdicts)
    for v in _ORDER:
        if v in verdicts:
            return v
    return "NOT COVERED"


def requirement_status(spec: Spec, checks: list[dict]) -> list[dict]:
    """One entry per requirement: its criteria, checks and rolled-up status."""
    by_req: dict[str, list[dict]] = {r.id: [] for r in spec.requirements}
    for check in checks:
        for rid in check["verifies"]:
            by_req.setdefault(rid, []).append(check)
    out = []
    for r in spec.requirements:
        mine = by_req[r.id]
        if r.waived is not None and not mine:
            status = "WAIVED"
        elif not mine:
            status = "NOT COVERED"
        else:
            status = worst(c["verdict"] for c in mine)
        out.append({
            "id": r.id,
            "title": r.title,
            "text": r.text,
            "derived_from": list(r.derived_from),
            "waived": r.waived,
            "criteria": sorted({c["criterion"] for c in mine}),
            "checks": [c["node"] for c in mine],
            "status": status,
            # what the verdicts of its checks come with (criteria.annotate, the plug-ins' own)
            "warnings": [{"check": c["node"], **w} for c in mine for w in c.get("warnings") or ()],
        })
    return out


def real_event_status(spec: Spec, requirements: list[dict]) -> list[dict]:
    """Real events with the requirements derived from them; waived requirements do not count."""
    out = []
    for e in spec.real_events:
        mine = [r for r in requirements if e.id in r["derived_from"]]
        judged = [r["status"] for r in mine if r["status"] != "WAIVED"]
        out.append({"id": e.id, "title": e.title, "text": e.text,
                    "requirements": [r["id"] for r in mine], "status": worst(judged)})
    return out
