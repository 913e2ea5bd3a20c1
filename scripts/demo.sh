#!/usr/bin/env bash
# Quick start 1: set up, then validate the bundled example and write the HTML report.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# exit status 1 means the model was found invalid somewhere: that is a result, not a failure
set +e
.venv/bin/vdspec run requirements/compact_car.yaml \
    --json reports/compact_car.json --html reports/compact_car.html
status=$?
set -e
[ "$status" -le 1 ] || exit "$status"
echo "Open the report: file://$(pwd)/reports/compact_car.html"
