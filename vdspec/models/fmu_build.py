"""Build an FMI 2.0 FMU from a C source tree with the system C compiler.

Source tree layout (``models/single_track/`` is the example)::

    <source_dir>/modelDescription.xml
    <source_dir>/sources/*.c, *.h
    <source_dir>/resources/...        (optional, copied into the FMU as is)

``build_fmu`` compiles every ``sources/*.c`` into one shared library
``binaries/<platform>/<modelIdentifier>.so`` (the platform folder FMPy looks in, e.g. ``linux64``)
and zips it with ``modelDescription.xml``, the sources and the resources into the ``.fmu``.
The archive is written to a temporary file next to the target and renamed into place, so
concurrent builds (pytest-xdist workers) never see a half-written FMU.

Command line (the documented build command)::

    python -m vdspec.models.fmu_build models/single_track build/single_track.fmu [--force]
"""

from __future__ import annotations

import argparse
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from vdspec.errors import Location, ModelError

__all__ = ["build_fmu", "fmi2_include_dir", "main"]

_COMPILER_HINT = (
    "install a C compiler (Debian/Ubuntu: apt-get install gcc; Fedora: dnf install gcc; "
    "macOS: xcode-select --install) or point the CC environment variable at one"
)

# fixed zip entry timestamp: the same sources give the same archive layout and metadata
_ZIP_DATE = (2020, 1, 1, 0, 0, 0)


def fmi2_include_dir() -> Path:
    """The folder with the FMI 2.0 C headers (``fmi2Functions.h``) that ships with FMPy."""
    import fmpy

    return Path(fmpy.__file__).resolve().parent / "c-code"


def _platform() -> tuple[str, str, list[str]]:
    """(FMI 2.0 platform folder, shared library extension, extra link flags)."""
    import fmpy

    if sys.platform.startswith("linux"):
        return fmpy.platform, ".so", ["-shared", "-lm"]
    if sys.platform == "darwin":
        return fmpy.platform, ".dylib", ["-dynamiclib"]
    raise ModelError(
        f"building FMUs from C sources is not supported on {sys.platform}",
        hint="build the FMU with your modelling tool or on Linux/macOS and point model.fmu at it",
    )


def _source_files(source_dir: Path) -> list[Path]:
    return sorted(p for p in source_dir.rglob("*") if p.is_file() and "__pycache__" not in p.parts)


def _model_identifiers(xml_path: Path) -> list[str]:
    try:
        root = ET.parse(xml_path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise ModelError(
            f"cannot read {xml_path}: {exc}",
            location=Location(str(xml_path)),
            hint="modelDescription.xml must be a well-formed FMI 2.0 model description",
        ) from None
    if root.get("fmiVersion") != "2.0":
        raise ModelError(
            f"{xml_path}: fmiVersion is {root.get('fmiVersion')!r}, build_fmu builds FMI 2.0 FMUs only",
            location=Location(str(xml_path)),
        )
    ids = []
    for tag in ("ModelExchange", "CoSimulation"):
        element = root.find(tag)
        if element is not None:
            mid = element.get("modelIdentifier")
            if not mid:
                raise ModelError(f"{xml_path}: <{tag}> has no modelIdentifier", location=Location(str(xml_path)))
            if mid not in ids:
                ids.append(mid)
    if not ids:
        raise ModelError(
            f"{xml_path}: neither <ModelExchange> nor <CoSimulation> is declared",
            location=Location(str(xml_path)),
            hint="add <CoSimulation modelIdentifier=\"...\"/> and/or <ModelExchange .../>",
        )
    return ids


def _is_up_to_date(fmu_path: Path, sources: list[Path]) -> bool:
    if not fmu_path.is_file():
        return False
    built = fmu_path.stat().st_mtime
    return all(src.stat().st_mtime < built for src in sources)


def _compile(cc: str, c_files: list[Path], include_dirs: list[Path], out: Path, link_flags: list[str]) -> None:
    cmd = [
        *shlex.split(cc),
        "-O2",
        "-fPIC",
        "-fvisibility=hidden",  # export only the FMI functions (declared with default visibility)
        "-Wall",
        *[f"-I{d}" for d in include_dirs],
        *[str(f) for f in c_files],
        "-o",
        str(out),
        *link_flags,
    ]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    except FileNotFoundError:
        raise ModelError(f"cannot build the FMU: the C compiler {cc!r} was not found", hint=_COMPILER_HINT) from None
    except OSError as exc:
        raise ModelError(f"cannot build the FMU: running {cc!r} failed: {exc}", hint=_COMPILER_HINT) from None
    if proc.returncode != 0:
        output = (proc.stdout + proc.stderr).strip()
        raise ModelError(
            f"compiling the FMU failed (exit code {proc.returncode}):\n"
            f"  $ {shlex.join(cmd)}\n{output}",
            location=Location(str(c_files[0])),
            hint="fix the C sources (the compiler output above names file and line); if the compiler "
            "itself is broken, reinstall it (Debian/Ubuntu: apt-get install gcc)",
        )


def build_fmu(source_dir: Path, fmu_path: Path, force: bool = False) -> Path:
    """Compile ``source_dir`` into the FMU ``fmu_path`` and return ``fmu_path``.

    Skips the build when ``fmu_path`` is newer than every file under ``source_dir`` (unless
    ``force``). Raises ``ModelError`` when the tree is incomplete, no C compiler is found, or
    compilation fails (the message carries the compiler output).
    """
    source_dir = Path(source_dir)
    fmu_path = Path(fmu_path)
    xml_path = source_dir / "modelDescription.xml"
    if not source_dir.is_dir():
        raise ModelError(
            f"the FMU source folder {source_dir} does not exist",
            hint="expected <folder>/modelDescription.xml and <folder>/sources/*.c",
        )
    if not xml_path.is_file():
        raise ModelError(
            f"the FMU source folder {source_dir} has no modelDescription.xml",
            location=Location(str(source_dir)),
            hint="expected <folder>/modelDescription.xml and <folder>/sources/*.c",
        )
    sources = _source_files(source_dir)
    c_files = sorted((source_dir / "sources").glob("*.c"))
    if not c_files:
        raise ModelError(
            f"the FMU source folder {source_dir} has no sources/*.c",
            location=Location(str(source_dir)),
            hint="put the C implementation of the FMI 2.0 functions in <folder>/sources/",
        )
    if not force and _is_up_to_date(fmu_path, sources):
        return fmu_path

    identifiers = _model_identifiers(xml_path)
    platform, ext, link_flags = _platform()
    cc = os.environ.get("CC") or "cc"
    if shutil.which(shlex.split(cc)[0]) is None:
        raise ModelError(f"cannot build the FMU {fmu_path}: no C compiler {cc!r} on PATH", hint=_COMPILER_HINT)

    include_dirs = [source_dir / "sources", fmi2_include_dir()]
    fmu_path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="vdspec-fmu-build-") as tmp:
        tmpdir = Path(tmp)
        binaries = []
        for mid in identifiers:
            lib = tmpdir / f"{mid}{ext}"
            _compile(cc, c_files, include_dirs, lib, link_flags)
            binaries.append((lib, f"binaries/{platform}/{mid}{ext}"))

        fd, tmp_fmu = tempfile.mkstemp(prefix=f".{fmu_path.name}.", suffix=".tmp", dir=fmu_path.parent)
        os.close(fd)
        try:
            with zipfile.ZipFile(tmp_fmu, "w", compression=zipfile.ZIP_DEFLATED) as zf:
                _add(zf, xml_path, "modelDescription.xml")
                for lib, arcname in binaries:
                    _add(zf, lib, arcname, mode=0o755)
                for src in sources:
                    rel = src.relative_to(source_dir).as_posix()
                    if rel == "modelDescription.xml":
                        continue
                    if rel.startswith(("sources/", "resources/", "documentation/")):
                        _add(zf, src, rel)
            os.replace(tmp_fmu, fmu_path)
        except BaseException:
            Path(tmp_fmu).unlink(missing_ok=True)
            raise
    return fmu_path


def _add(zf: zipfile.ZipFile, path: Path, arcname: str, mode: int = 0o644) -> None:
    info = zipfile.ZipInfo(arcname, date_time=_ZIP_DATE)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = (0o100000 | mode) << 16
    zf.writestr(info, path.read_bytes())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m vdspec.models.fmu_build",
        description="Build an FMI 2.0 FMU (model exchange and/or co-simulation) from C sources.",
    )
    parser.add_argument("source_dir", type=Path, help="folder with modelDescription.xml and sources/*.c")
    parser.add_argument("fmu_path", type=Path, help="the .fmu file to write")
    parser.add_argument("--force", action="store_true", help="rebuild even if the FMU is up to date")
    args = parser.parse_args(argv)
    sources = _source_files(args.source_dir) if args.source_dir.is_dir() else []
    fresh = not args.force and sources and _is_up_to_date(args.fmu_path, sources)
    try:
        out = build_fmu(args.source_dir, args.fmu_path, force=args.force)
    except ModelError as exc:
        print(str(exc), file=sys.stderr)
        return 2
    print(f"{out}: {'up to date' if fresh else 'built'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
