"""The options, argument types, exit codes and parser every ``quav-harness`` command shares.

Every command reports a bad command line the same way: one line on stderr naming the
argument and its allowed range, and exit status 2 (``EXIT_USAGE``); no traceback. A
missing optional dependency is :class:`MissingDependency`: exit status 1 and the ``pip
install`` command that adds it. ``--out``, ``--jobs`` and ``--quiet`` mean the same in
every command (:func:`add_out`, :func:`add_jobs`, :func:`add_quiet`, :func:`resolve_jobs`),
and every command's ``--help`` ends with its exit codes (:func:`exit_codes`).
"""

from __future__ import annotations

import argparse
import math
import os
import textwrap
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn

__all__ = [
    "EXIT_OK",
    "EXIT_FAILED",
    "EXIT_USAGE",
    "EXIT_INTERRUPTED",
    "MissingDependency",
    "Interrupted",
    "OneLineParser",
    "HelpFormatter",
    "number",
    "exit_codes",
    "add_out",
    "add_jobs",
    "add_quiet",
    "resolve_jobs",
]

EXIT_OK = 0
#: a failure (a check or step that did not pass) or a missing optional dependency
EXIT_FAILED = 1
#: bad input: the command line or a file it names
EXIT_USAGE = 2
#: Ctrl-C (128 + SIGINT, as a shell reports it)
EXIT_INTERRUPTED = 130

_EXIT_HEADING = "exit status:"


class MissingDependency(RuntimeError):
    """An optional dependency is not installed: exit status 1 and the command that installs it."""

    def __init__(self, what: str, install: str) -> None:
        self.what = what
        self.install = install
        super().__init__(f"{what}: pip install {install}")


class Interrupted(KeyboardInterrupt):
    """Ctrl-C in a study: ``partial`` holds what was finished by then, so the command can write it."""

    def __init__(self, partial: Any, what: str) -> None:
        self.partial = partial
        self.what = what
        super().__init__(what)


class HelpFormatter(argparse.HelpFormatter):
    """argparse's formatter, except that the exit-code table of the epilog keeps its lines."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        if text.startswith(_EXIT_HEADING):
            return "".join(indent + line for line in text.splitlines(keepends=True))
        return super()._fill_text(text, width, indent)


class OneLineParser(argparse.ArgumentParser):
    """argparse with a one-line error, exit status 2 and the exit codes kept as lines in --help."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def exit_codes(failed: str | None = None, interrupted: str | None = None, done: str = "done") -> str:
    """The exit-code table that ends a command's --help.

    ``failed``: what else exit status 1 means there (besides a missing optional dependency);
    ``interrupted``: what Ctrl-C leaves behind; ``done``: what 0 means.
    """
    missing = "an optional dependency is missing (the message gives the pip install command)"
    rows = [
        ("0", done),
        ("1", f"{failed}, or {missing}" if failed else missing),
        ("2", "bad input: one line on stderr naming the argument or file field and what is allowed"),
        ("130", f"interrupted (Ctrl-C): {interrupted}" if interrupted else "interrupted (Ctrl-C)"),
    ]
    lines = [_EXIT_HEADING]
    for code, text in rows:
        wrapped = textwrap.wrap(text, width=70)
        lines.append(f"  {code:<5}{wrapped[0]}")
        lines += [" " * 7 + w for w in wrapped[1:]]
    return "\n".join(lines) + "\n"


def out_dir(text: str) -> Path:
    """An argparse ``type`` for ``--out DIR``: a folder, or a path where one can be made
    (no existing file on the way), checked before any work is done."""
    path = Path(text)
    for part in (path, *path.parents):
        if part.exists():
            if not part.is_dir():
                raise argparse.ArgumentTypeError(
                    f"{text}: {'is a file' if part == path else f'{part} is a file'}, not a folder")
            break
    return path


def add_out(p: argparse.ArgumentParser, writes: str, default: Path = Path("results")) -> None:
    """``--out DIR``: where the command writes (``writes``: what, relative to DIR)."""
    p.add_argument("--out", type=out_dir, default=default, metavar="DIR",
                   help=f"output folder (default: {default}); writes {writes}")


def add_jobs(p: argparse.ArgumentParser, unit: str = "flights") -> None:
    """``--jobs/-j N``: the same meaning in every command (:func:`resolve_jobs`)."""
    p.add_argument("--jobs", "-j", type=number(int, 1), default=None, metavar="N",
                   help=f"{unit} at once (default: the cpu count; never more than there are {unit})")


def add_quiet(p: argparse.ArgumentParser, keeps: str = "the last line") -> None:
    """``--quiet/-q``: no progress (``keeps``: what is still printed)."""
    p.add_argument("--quiet", "-q", action="store_true", help=f"no progress output; prints {keeps}")


def resolve_jobs(jobs: int | None, n_tasks: int) -> int:
    """The workers for ``n_tasks`` tasks: ``--jobs`` (default: the cpu count), at most one per task, at least 1."""
    n = jobs if jobs is not None else (os.cpu_count() or 1)
    return max(1, min(int(n), int(n_tasks)))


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
