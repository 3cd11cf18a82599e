"""Argument types and the parser shared by every ``quav-harness`` command.

Every command reports a bad command line the same way: one line on stderr naming the
argument and its allowed range, and exit status 2 (``EXIT_USAGE``); no traceback.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import Any


EXIT_USAGE = 2


class OneLineParser(argparse.ArgumentParser):
    """argparse with a one-line error and exit status 2."""

    def error(self, message: str) -> Any:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def number(kind: type = float, lo: float = -math.inf, hi: float = math.inf,
           lo_closed: bool = True, hi_closed: bool = True) -> Callable[[str], Any]:
    """An argparse ``type`` for an int or float in a range, e.g. ``number(int, 1)`` is [1, inf)."""
    lo_closed = lo_closed and math.isfinite(lo)
    hi_closed = hi_closed and math.isfinite(hi)
    allowed = f"{'[' if lo_closed else '('}{lo:g}, {hi:g}{']' if hi_closed else ')'}"

    def convert(text: str) -> Any:
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not {'an integer' if kind is int else 'a number'}") from None
        f = float(v)
        inside = math.isfinite(f) and (f >= lo if lo_closed else f > lo) and (f <= hi if hi_closed else f < hi)
        if not inside:
            raise argparse.ArgumentTypeError(f"{text} is outside the allowed range {allowed}")
        return v

    return convert
