#!/usr/bin/env bash
# The static checks CI runs before the tests (CONTRIBUTING.md): ruff's rules and mypy, both
# configured in pyproject.toml. Run after scripts/setup.sh; exits non-zero on any finding.
set -euo pipefail
cd "$(dirname "$0")/.."
.venv/bin/ruff check .
.venv/bin/mypy
