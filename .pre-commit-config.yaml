# pre-commit (https://pre-commit.com): the checks CI runs (scripts/lint.sh), on every commit.
#   .venv/bin/pip install pre-commit && .venv/bin/pre-commit install
# The hooks use the project's own .venv (scripts/setup.sh installs ruff, mypy and the stubs with
# the test extras), so a commit is checked with the versions and settings CI uses.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff (pyproject.toml [tool.ruff])
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types: [python]
      - id: mypy
        name: mypy (pyproject.toml [tool.mypy], the whole package)
        entry: .venv/bin/mypy
        language: system
        types: [python]
        pass_filenames: false
