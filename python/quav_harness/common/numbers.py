"""Numbers as the reports and progress lines print them: one formatter for every command.

``number_text(v, ".4g")`` formats a number with a format spec and prints ``n/a`` (or ``missing``)
for a value that is None, NaN or infinite; a value that is not a number prints as itself.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["number_text"]


def number_text(v: Any, spec: str = ".4g", missing: str = "n/a") -> str:
    """``v`` formatted with ``spec``; ``missing`` for None, NaN or +-inf; ``str(v)`` if not a number."""
    if v is None:
        return missing
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    return format(f, spec) if math.isfinite(f) else missing
