"""The files that make up the model under test: what the cache key hashes and what travels to
Dask workers on other machines.

An FMU is one file. A Python model is its file plus the modules it imports from its own folder
(``import helpers``, ``from vehicle.tyres import pacejka``: ``helpers.py``, ``vehicle/__init__.py``,
``vehicle/tyres.py`` beside the model file), found by reading the import statements, recursively;
installed packages are not part of it. Data files a Python model opens at run time are not found
this way (docs/execution.md).
"""

from __future__ import annotations

import ast
import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

from vdspec.spec.model import ModelSpec

__all__ = ["model_files", "files_digest", "ModelBundle", "bundle", "materialize"]


def _imported(tree: ast.AST, path: Path, root: Path) -> list[Path]:
    """The files under ``root`` that the imports of ``tree`` (the source of ``path``) run:
    absolute imports from ``root``, relative ones (``from .pacejka import f``) from the
    importing file's package."""
    found: list[Path] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                found += _module_files(root, a.name)
        elif isinstance(node, ast.ImportFrom):
            base = root
            if node.level:
                base = path.parent
                for _ in range(node.level - 1):
                    base = base.parent
            head = node.module.split(".") if node.module else []
            if head:
                found += _module_files(base, ".".join(head))
            for a in node.names:
                found += _module_files(base, ".".join([*head, a.name]))
    return found


def _module_files(root: Path, module: str) -> list[Path]:
    """The files under ``root`` that importing ``module`` runs (packages and the module)."""
    parts = module.split(".")
    found = []
    for i in range(1, len(parts) + 1):
        base = root.joinpath(*parts[:i])
        if (base / "__init__.py").is_file():
            found.append(base / "__init__.py")
        elif base.with_suffix(".py").is_file():
            found.append(base.with_suffix(".py"))
            break
        elif not base.is_dir():  # a folder without __init__.py is a namespace package
            break
    return found


def model_files(spec: ModelSpec) -> dict[str, Path]:
    """Relative name -> file of the model: the FMU, or the Python file and its local imports."""
    main = Path(spec.path).resolve()
    if spec.kind != "python":
        return {main.name: main}
    root = main.parent.resolve()
    files: dict[str, Path] = {}
    todo = [main]
    while todo:
        path = todo.pop()
        rel = path.relative_to(root).as_posix()
        if rel in files:
            continue
        files[rel] = path
        try:
            tree = ast.parse(path.read_bytes(), filename=str(path))
        except (OSError, SyntaxError, ValueError):
            continue  # the worker reports an unreadable model file when it loads it
        todo.extend(p for p in _imported(tree, path, root) if p.resolve().is_relative_to(root))
    return dict(sorted(files.items()))


def files_digest(files: dict[str, Path]) -> str:
    """sha256 over the names and bytes of the files."""
    h = hashlib.sha256()
    for rel, path in files.items():
        h.update(rel.encode() + b"\0")
        try:
            h.update(hashlib.sha256(path.read_bytes()).digest())
        except OSError:
            h.update(b"<missing>")
    return h.hexdigest()


@dataclass(frozen=True)
class ModelBundle:
    """The model's files as bytes, for a worker that cannot see the controller's folders."""

    digest: str
    main: str                       # relative name of the FMU or the Python model file
    files: dict[str, bytes]


def bundle(spec: ModelSpec, digest: str) -> ModelBundle:
    files = model_files(spec)
    main = Path(spec.path).resolve()
    return ModelBundle(digest, main.relative_to(main.parent).as_posix(),
                       {rel: path.read_bytes() for rel, path in files.items()})


def materialize(b: ModelBundle, folder: Path) -> Path:
    """Write the bundle's files into ``folder / digest`` once; the main file's path there."""
    root = Path(folder) / b.digest[:16]
    main = root / b.main
    if not main.is_file():
        for rel, data in b.files.items():
            target = root / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
            os.chmod(target, 0o644)
    return main
