"""The report's verdicts (paper versus ours) and the lookups of its JSON inputs.

Tables and numbers are :mod:`quav_harness.common.markdown`'s (one of each for every study)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from quav_harness.common.numbers import finite_or_none


def _ratio(ours: float | None, paper: float) -> str:
    if ours is None or not math.isfinite(ours) or paper == 0:
        return "n/a"
    return f"{ours / paper:.3g}x"


def _see(anchor: str) -> str:
    """', see [a](#a)' for each ';'-separated section title in ``anchor``."""
    titles = [a.strip() for a in anchor.split(";") if a.strip()]
    if not titles:
        return ""
    return ", see " + " and ".join(f"[{a}](#{a.lower().replace(' ', '-')})" for a in titles)


def _verdict(ours: float | None, paper: float, rel: float = 0.1, anchor: str = "") -> str:
    if ours is None or not math.isfinite(ours):
        return "not measured"
    if abs(ours - paper) <= rel * abs(paper):
        return "agrees (within 10 %)"
    return f"differs ({_ratio(ours, paper)}){_see(anchor)}"


_agree_verdict = _verdict  # the rows' default judge (a local _verdict may switch to _claim_verdict)


def _claim_verdict(ours: float | None, claim: float, anchor: str = "") -> str:
    """A stated maximum (error, rise time) read as a bound: met at or below it."""
    if ours is None or not math.isfinite(ours):
        return "not measured"
    if ours <= claim:
        return f"meets the claim ({_ratio(ours, claim)})"
    return f"misses the claim ({_ratio(ours, claim)})"


def _bound_verdict(ours: float | None, bound: float, anchor: str = "") -> str:
    if ours is None or not math.isfinite(ours):
        return "not measured"
    if ours < bound:
        return "meets the bound"
    return f"exceeds the bound ({_ratio(ours, bound)}){_see(anchor)}"


#: A finite number or None (the report's inputs are JSON values that may be missing, NaN or text).
_fnum = finite_or_none


def _max_of(d: Any, keys: Sequence[str]) -> float | None:
    if not isinstance(d, Mapping):
        return None
    vals = [_fnum(d.get(k)) for k in keys]
    got = [v for v in vals if v is not None]
    return max(got) if got else None
