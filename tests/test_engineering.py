"""Engineering habits (CONTRIBUTING.md): one version everywhere, the linter's rules active."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
import synthetic  # noqa: E402

import vdspec  # noqa: E402
from vdspec.cli import main  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def test_one_version_for_the_package_the_command_and_the_results(capsys, tmp_path):
    assert metadata.version("vdspec") == vdspec.__version__
    with pytest.raises(SystemExit):
        main(["--version"])
    assert capsys.readouterr().out.strip() == f"vdspec {vdspec.__version__}"
    spec = synthetic.make_project(tmp_path)
    assert main(["run", str(spec), "--json", str(tmp_path / "r.json"), "--html", str(tmp_path / "r.html"),
                 "--executor", "serial"]) in (0, 1, 4)
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["vdspec_version"] == doc["provenance"]["vdspec_version"] == vdspec.__version__


def _tool(name: str) -> str:
    path = shutil.which(name, path=str(Path(sys.executable).parent))
    assert path, f"{name} is in the test extras"
    return path


def test_ci_runs_the_static_checks_before_the_tests():
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert ci.index("bash scripts/lint.sh") < ci.index("bash scripts/test.sh")
    lint = (ROOT / "scripts" / "lint.sh").read_text()
    assert ".venv/bin/ruff check ." in lint and ".venv/bin/mypy" in lint and "set -euo pipefail" in lint
    hooks = (ROOT / ".pre-commit-config.yaml").read_text()
    assert ".venv/bin/ruff check" in hooks and ".venv/bin/mypy" in hooks


def test_the_linter_ci_runs_fails_on_a_lint_error(tmp_path):
    """scripts/lint.sh runs `ruff check .` with pyproject.toml's rules: an unused import fails it,
    and so does a zip() that does not say whether its lengths must agree (B905)."""
    ruff = _tool("ruff")
    bad = tmp_path / "bad.py"
    bad.write_text("import os\n\n\ndef f(a, b):\n    return list(zip(a, b))\n")
    proc = subprocess.run([ruff, "check", "--config", str(ROOT / "pyproject.toml"), str(bad)],
                          capture_output=True, text=True)
    assert proc.returncode == 1 and "F401" in proc.stdout and "B905" in proc.stdout
    clean = subprocess.run([ruff, "check", "--config", str(ROOT / "pyproject.toml"), str(ROOT / "vdspec")],
                           capture_output=True, text=True)
    assert clean.returncode == 0, clean.stdout


def test_the_type_checker_ci_runs_fails_on_a_type_error(tmp_path):
    """scripts/lint.sh runs mypy with pyproject.toml's settings (check_untyped_defs among them):
    a None reaching an attribute access in an unannotated function body fails it. (That the
    package itself is clean is what scripts/lint.sh checks, before the tests.)"""
    mypy = _tool("mypy")
    bad = tmp_path / "bad.py"
    bad.write_text("import re\n\n\ndef first_word(text):\n    return re.match(r'\\w+', text).group(0)\n")
    proc = subprocess.run([mypy, "--config-file", str(ROOT / "pyproject.toml"), "--cache-dir",
                           str(tmp_path / "cache"), str(bad)], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 1 and "[union-attr]" in proc.stdout, proc.stdout
