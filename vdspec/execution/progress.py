"""Progress of the simulation batches, on stderr (stdout never changes).

On a terminal: a tqdm bar per batch (a maneuver's runs): runs done of submitted, workers,
elapsed time and ETA. Elsewhere (CI logs): one line per batch when it ends.
"""

from __future__ import annotations

import sys
import threading
import time

__all__ = ["Progress", "progress_for"]


def where(executor: str, workers: int) -> str:
    """"this process", "2 worker processes", "4 Dask workers"."""
    if executor == "serial":
        return "this process"
    plural = "s" if workers != 1 else ""
    if executor == "dask":
        return f"{workers} Dask worker{plural}"
    return f"{workers} worker process{'es' if workers != 1 else ''}"


class Progress:
    """No progress shown; the base of the others (every method may be called from any thread)."""

    def __init__(self):
        self.begin("", "processes", 1)

    def begin(self, name: str, executor: str, workers: int) -> None:
        self.name, self.executor, self.workers = name, executor, workers
        self.total = self.done = self.cached = 0
        self.start = time.perf_counter()
        self._lock = threading.Lock()

    def submitted(self, cached: bool) -> None:
        with self._lock:
            self.total += 1
            if cached:
                self.cached += 1
                self.done += 1
            self._show()

    def finished(self) -> None:
        with self._lock:
            self.done += 1
            self._show()

    def end(self, interrupted: bool = False) -> None:
        pass

    def _show(self) -> None:
        pass

    def summary(self) -> str:
        if self.total and self.cached == self.total:
            return (f"vdspec: {self.name}: {self.total} simulation{'s' if self.total != 1 else ''}, "
                    f"all from the cache, in {time.perf_counter() - self.start:.1f} s")
        workers = where(self.executor, self.workers)
        cached = f", {self.cached} from the cache" if self.cached else ""
        return (f"vdspec: {self.name}: {self.total} simulation{'s' if self.total != 1 else ''}"
                f"{cached} on {workers} in {time.perf_counter() - self.start:.1f} s")


class LineProgress(Progress):
    """One line per batch, when it ends."""

    def __init__(self, stream=None):
        super().__init__()
        self.stream = stream or sys.stderr

    def end(self, interrupted: bool = False) -> None:
        if self.total and not interrupted:
            print(self.summary(), file=self.stream, flush=True)


class BarProgress(Progress):
    """A tqdm bar per batch."""

    def __init__(self, stream=None):
        self._bar = None
        super().__init__()
        self.stream = stream or sys.stderr

    def begin(self, name: str, executor: str, workers: int) -> None:
        super().begin(name, executor, workers)
        self._bar = None

    def _show(self) -> None:
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(total=0, desc=f"{self.name}: simulating", unit="run", file=self.stream,
                             leave=False, dynamic_ncols=True,
                             postfix=where(self.executor, self.workers))
        self._bar.total = self.total
        self._bar.n = self.done
        self._bar.refresh()

    def end(self, interrupted: bool = False) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        if self.total and not interrupted:
            print(self.summary(), file=self.stream, flush=True)


def progress_for(stream=None) -> Progress:
    """A bar on a terminal, one line per batch otherwise."""
    stream = stream or sys.stderr
    isatty = getattr(stream, "isatty", None)
    return BarProgress(stream) if isatty is not None and isatty() else LineProgress(stream)
