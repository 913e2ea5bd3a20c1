"""The HTML traceability report, rendered from the results document only.

    from vdspec.report import render_html, write_html
    write_html(results_doc, "reports/compact_car.html")

The input is the JSON-able results document described in docs/results-schema.md
(``"schema": "vdspec-results/1"``, SI units, null for undefined values); docs/report.md
describes what the report shows and how to read it.
"""

from vdspec.report.html import SCHEMA, render_html, rollup, validate_results, write_html

__all__ = ["SCHEMA", "render_html", "rollup", "validate_results", "write_html"]
