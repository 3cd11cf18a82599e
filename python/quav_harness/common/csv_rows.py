"""Rows (dicts) as a CSV file: the columns in the order they first appear, None as an empty cell."""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

__all__ = ["write_csv"]


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]], empty_header: Sequence[str] = ()) -> None:
    """Write ``rows`` to ``path``; the header is every key in first-seen order (``empty_header`` for no row)."""
    keys: list[str] = list(dict.fromkeys(k for r in rows for k in r)) if rows else list(empty_header)
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in keys})
