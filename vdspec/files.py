"""Writing output files: atomically (never a half-written report), with user-facing errors."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from vdspec.errors import VdspecError


class OutputError(VdspecError):
    """An output file (results JSON, HTML report) cannot be written."""


def write_atomic(path: str | os.PathLike, text: str, what: str) -> Path:
    """Write `text` to `path` via a temporary file in the same folder and os.replace.

    A reader never sees a partial file, and a failed write leaves the previous file untouched
    and no temporary file behind. OS errors become an OutputError naming `what` and the path.
    """
    target = Path(path)
    if target.is_dir():
        example = target / ("report.html" if "HTML" in what else "results.json")
        raise OutputError(f"cannot write the {what} to {target}: it is a folder",
                          hint=f"give a file name, e.g. {example}")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as exc:
        raise OutputError(f"cannot write the {what} to {target}: {exc.strerror or exc}",
                          hint="choose a folder you can write to") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(text.encode("utf-8"))
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except OSError as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise OutputError(f"cannot write the {what} to {target}: {exc.strerror or exc}",
                          hint="choose a folder you can write to") from None
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return target
