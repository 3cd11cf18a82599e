"""The reports' one markdown module (quav_harness.common.markdown): tables and number formatters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quav_harness.common.markdown import cell, fixed, number_text, percent, sig, table
from quav_harness.common.numbers import finite_or_none


def test_a_table_has_a_header_an_alignment_row_and_one_line_per_row() -> None:
    # GIVEN a header of two columns and two rows
    # WHEN it is rendered without alignments
    lines = table(["law", "PM [deg]"], [["ASMC", "45.0"], ["PID", "60.1"]])
    # THEN the header, the default rule and the rows come out as GitHub markdown, in order
    assert lines == ["| law | PM [deg] |", "|---|---|", "| ASMC | 45.0 |", "| PID | 60.1 |"]


def test_each_column_gets_its_own_alignment() -> None:
    # GIVEN four columns aligned default, left, right and centre
    # WHEN the table is rendered
    lines = table(["a", "b", "c", "d"], [], align=["", "left", "right", "center"])
    # THEN the alignment row carries one marker per column and there are no body lines
    assert lines == ["| a | b | c | d |", "|---|:---|---:|:---:|"]


def test_a_bar_in_a_cell_is_escaped_so_the_columns_stay_put() -> None:
    # GIVEN a cell holding a norm |x| and a header with ||e||
    # WHEN the table is rendered
    lines = table(["max ||e|| [m]"], [["|x| = 2"]])
    # THEN every literal bar is escaped and each line still has exactly two cell delimiters
    assert lines[0] == "| max \\|\\|e\\|\\| [m] |" and lines[2] == "| \\|x\\| = 2 |"
    assert all(line.replace("\\|", "").count("|") == 2 for line in lines)
    # AND a line break inside a cell cannot end the row
    assert cell("two\nlines") == "two lines"


def test_cells_that_are_not_text_print_as_themselves() -> None:
    # GIVEN numbers and None as cells (callers format first; a raw value must not crash the table)
    # WHEN the table is rendered
    lines = table(["n", "x"], [[3, None]])
    # THEN they are written with str()
    assert lines[2] == "| 3 | None |"


def test_a_shape_mistake_is_an_error_not_a_shifted_column() -> None:
    # GIVEN a row one cell short, alignments that do not match the header, or no header
    # WHEN a table is asked for
    # THEN it raises, naming the mistake
    with pytest.raises(ValueError, match="row 2 has 1 cells for 2 columns"):
        table(["a", "b"], [["1", "2"], ["3"]])
    with pytest.raises(ValueError, match="1 alignments for 2 columns"):
        table(["a", "b"], [], align=["left"])
    with pytest.raises(ValueError, match="alignment 'middle'"):
        table(["a"], [], align=["middle"])  # type: ignore[list-item]
    with pytest.raises(ValueError, match="at least one column"):
        table([], [])


def test_a_missing_number_says_n_a_whatever_its_form() -> None:
    # GIVEN None, NaN, +-inf as Python floats and as numpy scalars
    for missing in (None, math.nan, math.inf, -math.inf, np.float64("nan"), np.float32("inf")):
        # WHEN any formatter prints it
        # THEN it is n/a (or the caller's own text), never 'nan'
        assert number_text(missing) == "n/a" and number_text(missing, missing="-") == "-"
        assert sig(missing) == fixed(missing, 2) == percent(missing) == "n/a"
    # AND a value that is not a number prints as itself
    assert number_text("case1") == "case1"


def test_infinity_can_be_kept_where_it_means_something() -> None:
    # GIVEN a gain margin without a phase crossover (inf) and a NaN
    # WHEN they are printed with keep_inf
    # THEN inf stays 'inf' (signed), while NaN is still missing
    assert fixed(math.inf, 1, keep_inf=True) == "inf" and fixed(-math.inf, 1, keep_inf=True) == "-inf"
    assert fixed(math.nan, 1, keep_inf=True) == "n/a"


def test_the_formatters_round_as_format_specs_do() -> None:
    # GIVEN numbers, numpy scalars among them
    # WHEN they are formatted
    # THEN significant digits, fixed decimals and percentages print as the reports quote them
    assert number_text(0.123456) == "0.1235" and number_text(2, ".3f") == "2.000"
    assert sig(0.0123456, 3) == "0.0123" and sig(np.float64(12345.0)) == "1.234e+04"
    assert fixed(1.25, 1) == "1.2" and fixed(np.float32(2.0), 3) == "2.000" and fixed(-0.5, 0) == "-0"
    assert percent(0.25) == "25 %" and percent(0.1234, 1) == "12.3 %" and percent(np.float64(1.0)) == "100 %"
    assert number_text(-0.00123, "+.3g") == "-0.00123" and number_text(5, "+.2e") == "+5.00e+00"


def test_finite_or_none_reads_a_json_value_as_a_number_when_it_is_one() -> None:
    # GIVEN JSON-ish values
    # WHEN they are read as numbers
    # THEN a finite number is a float and anything else is None
    assert finite_or_none(3) == 3.0 and finite_or_none("2.5") == 2.5
    assert finite_or_none(None) is None and finite_or_none(math.nan) is None and finite_or_none("x") is None


def test_the_studies_print_through_it() -> None:
    # GIVEN the margins study's row of a loop with an infinite gain margin
    from quav_harness.studies.margins import AxisMargins, markdown

    row = AxisMargins(law="asmc-arsmc", axis="phi", crossover_rad_s=12.34, phase_margin_deg=45.67,
                      gain_margin=math.inf, delay_margin_s=0.0123)
    # WHEN the study writes its table
    text = markdown([row])
    # THEN it is the shared table, with inf kept and fixed decimals
    assert text.splitlines()[1] == "|---|---|---|---|---|---|"
    assert text.splitlines()[2] == "| asmc-arsmc | phi | 12.3 | 45.7 | inf | 12.3 |"
