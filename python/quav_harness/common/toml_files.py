"""Reading a TOML file the harness's way: one line naming the file for an unreadable, non-UTF-8 or
malformed file (:class:`TomlFileError`); each kind of file (scenario, preset, objective, space)
turns it into its own error class, so its command keeps its one-line message and exit status; all
of them are :class:`~quav_harness.common.errors.InputError`.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from quav_harness.common.errors import InputError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["TomlFileError", "read_text", "parse_toml", "read_toml"]


class TomlFileError(InputError):
    """A TOML file cannot be read or parsed (one line, naming the file)."""


def read_text(path: str | Path, kind: str) -> str:
    """The UTF-8 text of ``path``, a ``kind`` file (e.g. "scenario")."""
    p = Path(path)
    try:
        return p.read_text(encoding="utf-8")
    except OSError as exc:
        raise TomlFileError(f"cannot read {kind} file {str(p)!r}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise TomlFileError(f"{kind} file {str(p)!r} is not UTF-8 text") from None


def parse_toml(text: str, source: str) -> dict[str, Any]:
    """The TOML table of ``text`` (from ``source``, named in the error)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise TomlFileError(f"{source}: TOML syntax error: {exc}") from None


def read_toml(path: str | Path, kind: str) -> dict[str, Any]:
    """:func:`read_text` then :func:`parse_toml`."""
    return parse_toml(read_text(path, kind), str(Path(path)))
