"""Helpers shared by the spec tests (test_spec_checks.py, test_spec_loader.py).

tests/ is not a package: the test files put this folder on sys.path and ``import spec_helpers``.

The fixture is specs/valid.yaml with its runs (specs/data) and model (specs/models); a test
changes one piece of its text with `mutate`, writes it with `make_spec` and asserts the message
and the file:line:col of the problem (`one_error`, `by_message`, `assert_at`).
"""

from __future__ import annotations

import shutil
from pathlib import Path

from vdspec.errors import Location, Problem
from vdspec.spec import check_spec

SPECS = Path(__file__).parent / "specs"
VALID = (SPECS / "valid.yaml").read_text()
ROOT = Path(__file__).resolve().parents[1]
FMU_SOURCE = ROOT / "models" / "single_track"


def make_spec(tmp_path: Path, text: str) -> Path:
    """Write `text` as spec.yaml next to copies of the fixture runs and model."""
    shutil.copytree(SPECS / "data", tmp_path / "data")
    shutil.copytree(SPECS / "models", tmp_path / "models")
    path = tmp_path / "spec.yaml"
    path.write_text(text)
    return path


def mutate(old: str, new: str, text: str = VALID) -> str:
    assert text.count(old) == 1, f"fixture text {old!r} must occur exactly once"
    return text.replace(old, new)


def where(text: str, needle: str, nth: int = 1) -> tuple[int, int]:
    """1-based (line, column) of the nth occurrence of `needle` in `text`."""
    pos = -1
    for _ in range(nth):
        pos = text.index(needle, pos + 1)
    line = text.count("\n", 0, pos) + 1
    column = pos - (text.rfind("\n", 0, pos) + 1) + 1
    return line, column


def errors(problems: list[Problem]) -> list[Problem]:
    return [p for p in problems if p.severity == "error"]


def one_error(path: Path) -> Problem:
    found = errors(check_spec(path))
    assert len(found) == 1, "\n".join(str(p) for p in found)
    return found[0]


def assert_at(problem: Problem, path: Path, text: str, needle: str, nth: int = 1, shift: int = 0) -> None:
    """The problem stands at the nth `needle` in `text` (`shift` columns to its right)."""
    line, column = where(text, needle, nth)
    assert problem.location == Location(str(path), line, column + shift), str(problem)


def by_message(problems: list[Problem], fragment: str) -> Problem:
    """The one problem whose message contains `fragment`."""
    matches = [p for p in problems if fragment in p.message]
    assert len(matches) == 1, "\n".join(str(p) for p in problems)
    return matches[0]
