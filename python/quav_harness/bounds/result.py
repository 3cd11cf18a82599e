"""The row type of the bounds report and its two renderings (a fixed-width text table and JSON).

The text table is a terminal's, not markdown; its numbers are :mod:`quav_harness.common.markdown`'s."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from quav_harness.common.jsonio import dumps, json_safe
from quav_harness.common.markdown import number_text

import numpy as np

__all__ = ["CheckResult", "format_table", "rel_diff", "to_json"]


@dataclass
class CheckResult:
    """One row of the bounds report.

    ``kind``: ``consistent`` (a corrected/consistent formula: must match), ``printed``
    (the paper's printed eq. (10): informational; ``passed`` means "behaved as expected",
    i.e. mismatch where ``expected_mismatch`` and match where not), ``bound_equality`` /
    ``bound_strict`` (eq. 32), ``closed_loop`` (check 5), ``adaptive`` (check 6), ``lyapunov``
    (eq. 32 along the runs of check 6).
    """

    name: str
    equation: str
    kind: str
    params: dict[str, Any]
    predicted_s: float
    measured_s: float
    rel_err: float
    tolerance: float
    passed: bool
    must_pass: bool
    expected_mismatch: bool
    criterion: str
    note: str = ""
    details: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = json_safe(asdict(self))
        return out


def rel_diff(measured: float, predicted: float) -> float:
    """(measured - predicted) / predicted (NaN when predicted is 0 or either is NaN)."""
    return (measured - predicted) / predicted if predicted != 0 else math.nan


def _fmt_params(p: dict[str, Any]) -> str:
    out = []
    for k, v in p.items():
        out.append(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}")
    return " ".join(out)


def _verdict(r: CheckResult) -> str:
    if r.kind == "printed":
        mismatch = r.expected_mismatch == r.passed  # what was observed
        what = "MISMATCH" if mismatch else "MATCH"
        return f"{what} (as expected)" if r.passed else f"{what} (UNEXPECTED)"
    return "PASS" if r.passed else "FAIL"


def format_table(rows: Sequence[CheckResult]) -> str:
    """The human-readable report printed by ``quav-harness bounds``."""
    w = max([len("check")] + [len(r.name) for r in rows])
    lines = [
        "Finite-time convergence claims of section III.A (eqs. 10, 16, 32, 19)",
        "rel diff = (measured - predicted) / predicted",
        f"{'#':>2}  {'check':<{w}} {'kind':<14} {'predicted [s]':>17} {'measured [s]':>17} {'rel diff':>10}  result",
    ]
    for n, r in enumerate(rows, 1):
        lines.append(
            f"{n:>2}  {r.name:<{w}} {r.kind:<14} {number_text(r.predicted_s, '.10g', '-'):>17} "
            f"{number_text(r.measured_s, '.10g', '-'):>17} {number_text(r.rel_err, '+.2e', '-'):>10}  {_verdict(r)}"
        )
        lines.append(f"    params: {_fmt_params(r.params)}")
        lines.append(f"    pass if: {r.criterion} (tol {r.tolerance:g})")
        if r.note:
            lines.append(f"    note: {r.note}")
    must = [r for r in rows if r.must_pass]
    info = [r for r in rows if not r.must_pass]
    lines.append(
        f"summary: {sum(r.passed for r in must)}/{len(must)} required checks pass; "
        f"{sum(r.passed for r in info)}/{len(info)} printed-formula rows behave as expected"
    )
    return "\n".join(lines)


def to_json(rows: Sequence[CheckResult]) -> str:
    """The JSON list printed by ``quav-harness bounds --json`` (NaN written as null)."""
    return dumps([r.to_dict() for r in rows])
