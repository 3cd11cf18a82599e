"""The progress reporter of every command: a tqdm bar on stderr, and the command's lines.

The bar is shown only on a terminal and never with ``--quiet``; lines (one per finished
flight or trial, whatever the command prints) go to stdout, above the bar when there is
one, and are dropped with ``--quiet`` unless the caller marks them as ``always`` (a
diverged flight, an error). Safe to call from several threads.
"""

from __future__ import annotations

import sys
import threading
import time
from types import TracebackType
from typing import Any, TextIO

from tqdm import tqdm

__all__ = ["Progress"]


class Progress:
    """``total`` items of ``unit`` (``"flight"``, ``"trial"``); see the module doc."""

    def __init__(self, total: int, unit: str, quiet: bool = False, stream: TextIO | None = None) -> None:
        self.total = int(total)
        self.quiet = quiet
        self.stream = stream
        self.done = 0
        self.t0 = time.perf_counter()
        self._lock = threading.Lock()
        show = not quiet and total > 1 and sys.stderr.isatty()
        self._bar: Any = tqdm(total=total, unit=unit, file=sys.stderr, leave=False, dynamic_ncols=True) if show else None

    @property
    def has_bar(self) -> bool:
        """True when a bar is drawn (a terminal, not quiet): lines that only report progress can be left out."""
        return self._bar is not None

    @property
    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def eta(self) -> float:
        """Seconds to go at the mean rate so far (inf before the first item)."""
        return self.elapsed / self.done * (self.total - self.done) if self.done else float("inf")

    def line(self, text: str, always: bool = False) -> None:
        """Print a line (not with --quiet, unless ``always``)."""
        if self.quiet and not always:
            return
        out = self.stream if self.stream is not None else sys.stdout
        with self._lock:
            if self._bar is not None:
                self._bar.write(text, file=out)
            else:
                print(text, file=out, flush=True)

    def advance(self, n: int = 1) -> int:
        """``n`` more items done; returns the count so far."""
        with self._lock:
            self.done += n
            if self._bar is not None:
                self._bar.update(n)
            return self.done

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
