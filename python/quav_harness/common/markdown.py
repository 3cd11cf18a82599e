"""The reports' markdown, one of each: tables and the number formatters every study prints with.

``table(header, rows, align)`` is a GitHub-flavoured markdown table as a list of lines: a header
row, the alignment row (``---``, ``:---``, ``---:`` or ``:---:`` per column) and one line per row;
a literal ``|`` in a cell (as in ``|x|``) is escaped so it does not end the cell.

The formatters print ``n/a`` (or the ``missing`` text given) for a value that is None, NaN or
infinite, so a report never shows ``nan``:

- ``number_text(v, spec)``: any format spec (a value that is not a number prints as itself);
  ``keep_inf=True`` prints an infinite value as ``inf`` / ``-inf`` (a gain margin without a
  phase crossover is infinite, not missing);
- ``sig(v, digits)``: significant digits (``.4g``);
- ``fixed(v, decimals)``: fixed decimals (``.3f``);
- ``percent(share, decimals)``: a share as a percentage (0.25 -> ``25 %``).

Imports nothing else from ``quav_harness`` (layer 0).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any, Literal

__all__ = ["Align", "cell", "table", "number_text", "sig", "fixed", "percent"]

#: A column's alignment: "" (the renderer's default, ``---``), "left", "right" or "center".
Align = Literal["", "left", "right", "center"]

_RULE: dict[str, str] = {"": "---", "left": ":---", "right": "---:", "center": ":---:"}


def cell(text: Any) -> str:
    """``text`` as one table cell: ``str(text)`` with each ``|`` escaped and line breaks as spaces."""
    return str(text).replace("|", "\\|").replace("\r\n", " ").replace("\n", " ")


def table(header: Sequence[Any], rows: Iterable[Sequence[Any]], align: Sequence[Align] | None = None
          ) -> list[str]:
    """The lines of a markdown table: ``header``, the alignment row, then ``rows``.

    ``align`` gives one alignment per column (default: ``---`` for every column). Every row must
    have as many cells as the header (ValueError otherwise: a short row would shift the columns).
    """
    n = len(header)
    if n == 0:
        raise ValueError("a table needs at least one column")
    al = list(align) if align is not None else [""] * n
    if len(al) != n:
        raise ValueError(f"{len(al)} alignments for {n} columns")
    bad = [a for a in al if a not in _RULE]
    if bad:
        raise ValueError(f"alignment {bad[0]!r}: one of {', '.join(repr(k) for k in _RULE)}")
    out = ["| " + " | ".join(cell(h) for h in header) + " |", "|" + "|".join(_RULE[a] for a in al) + "|"]
    for i, r in enumerate(rows):
        if len(r) != n:
            raise ValueError(f"row {i + 1} has {len(r)} cells for {n} columns")
        out.append("| " + " | ".join(cell(c) for c in r) + " |")
    return out


def number_text(v: Any, spec: str = ".4g", missing: str = "n/a", keep_inf: bool = False) -> str:
    """``v`` formatted with ``spec``; ``missing`` for None, NaN or +-inf; ``str(v)`` if not a number.

    With ``keep_inf`` an infinite value prints as ``inf`` / ``-inf`` instead of ``missing``.
    """
    if v is None:
        return missing
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    if math.isfinite(f):
        return format(f, spec)
    if keep_inf and math.isinf(f):
        return "inf" if f > 0 else "-inf"
    return missing


def sig(v: Any, digits: int = 4, missing: str = "n/a") -> str:
    """``v`` with ``digits`` significant digits (``missing`` for None/NaN/inf)."""
    return number_text(v, f".{digits}g", missing)


def fixed(v: Any, decimals: int, missing: str = "n/a", keep_inf: bool = False) -> str:
    """``v`` with ``decimals`` decimals (``missing`` for None/NaN, and for inf unless ``keep_inf``)."""
    return number_text(v, f".{decimals}f", missing, keep_inf)


def percent(share: Any, decimals: int = 0, missing: str = "n/a") -> str:
    """A share as a percentage with ``decimals`` decimals: 0.25 -> ``25 %`` (``missing`` for None/NaN)."""
    if share is None:
        return missing
    try:
        f = 100.0 * float(share)
    except (TypeError, ValueError):
        return str(share)
    return f"{f:.{decimals}f} %" if math.isfinite(f) else missing
