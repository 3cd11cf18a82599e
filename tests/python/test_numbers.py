"""The one number formatter of the reports and progress lines (quav_harness.common.numbers)."""

from __future__ import annotations

import math

from quav_harness.common.numbers import number_text
from quav_harness.reproduce.report_format import fixed, num
from quav_harness.tune.outputs import _fmt


def test_a_number_is_formatted_and_a_missing_one_says_so() -> None:
    assert number_text(0.123456) == "0.1235" and number_text(2, ".3f") == "2.000"
    for missing in (None, math.nan, math.inf, -math.inf):
        assert number_text(missing) == "n/a" and number_text(missing, missing="-") == "-"
    assert number_text("case1") == "case1"  # not a number: as itself


def test_the_reports_use_it() -> None:
    assert num(0.0123456, 3) == number_text(0.0123456, ".3g") == "0.0123"
    assert fixed(1.25, 1) == "1.2" and fixed(None, 1) == "n/a"
    assert _fmt(float("nan")) == "n/a" and _fmt(3.14159) == "3.142"
