"""A JSON value as a number, when it is one.

``finite_or_none(v)`` is the value as a float when it is a finite number, else None (the reports'
inputs are JSON values that may be missing, NaN or text). Printing numbers is
:mod:`quav_harness.common.markdown`'s job (``number_text``, ``fixed``, ``percent``).
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["finite_or_none"]


def finite_or_none(v: Any) -> float | None:
    """``float(v)`` when ``v`` is a finite number; None for None, NaN, +-inf or a value that is not a number."""
    if v is None:
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None
