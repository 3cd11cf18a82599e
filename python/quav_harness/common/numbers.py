"""Numbers as the reports and progress lines print them: one formatter for every command.

``number_text(v, ".4g")`` formats a number with a format spec and prints ``n/a`` (or ``missing``)
for a value that is None, NaN or infinite; a value that is not a number prints as itself.
``finite_or_none(v)`` is the value as a float when it is a finite number, else None.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["number_text", "finite_or_none"]


def number_text(v: Any, spec: str = ".4g", missing: str = "n/a") -> str:
    """``v`` formatted with ``spec``; ``missing`` for None, NaN or +-inf; ``str(v)`` if not a number."""
    if v is None:
        return missing
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    return format(f, spec) if math.isfinite(f) else missing


def finite_or_none(v: Any) -> float | None:
    """``float(v)`` when ``v`` is a finite number; None for None, NaN, +-inf or a value that is not a number."""
    if v is None:
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None
