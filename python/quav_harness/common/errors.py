"""The one error class of bad input: a file, a field or a value the user gave that the harness cannot use.

:class:`InputError` is a ``ValueError`` whose ``str()`` is one line, ``file: field: message (allowed: ...)``
(each part only when it is known and the message does not already say it). Every kind of input has
its subclass, kept under its own name for the code that catches it: ``TomlFileError`` (an unreadable
or malformed TOML file, :mod:`~quav_harness.common.toml_files`), ``ScenarioError`` and ``VehicleError``
(scenario, preset and vehicle files), ``ObjectiveError``, ``SpaceError`` and ``TuneError`` (the
tuner's files and options). The command line catches this class once and prints the line with exit
status 2 (``EXIT_USAGE``), never a traceback.

Imports nothing else from ``quav_harness`` (layer 0).
"""

from __future__ import annotations

__all__ = ["InputError", "one_line"]


def one_line(source: str, field: str, message: str, allowed: str = "") -> str:
    """``source: field: message (allowed: allowed)``, leaving out a part that is empty or that the
    message already contains (a message that names its own field is not prefixed twice)."""
    parts = [p for p in (source, field) if p and p not in message]
    text = ": ".join([*parts, message]) if message else ": ".join(parts)
    if allowed and allowed not in message:
        text += f" (allowed: {allowed})"
    return text


class InputError(ValueError):
    """Bad input, told in one line.

    ``source`` is the file (or option) the input came from, ``field`` the dotted key path in it
    (e.g. ``controller.arsmc.phi.alpha``), ``allowed`` what would be accepted; each may be empty.
    ``str(err)`` is :func:`one_line` of them.
    """

    def __init__(self, message: str, *, source: str = "", field: str = "", allowed: str = "") -> None:
        self.message = message
        self.source = source
        self.field = field
        self.allowed = allowed
        super().__init__(one_line(source, field, message, allowed))
