"""Report tables: best-value marks and number formatting, on hand-made summary rows."""

from __future__ import annotations

import math

import pandas as pd

from report.render import case_table, format_value


def rows(**columns):
    base = {"distributor": ["a", "b", "c"], "run_status": ["ran", "ran", "ran"], "load": [0, 0, 0]}
    return pd.DataFrame({**base, **columns})


def marks(table, heading):
    column = table.headings.index(heading)
    return [row[column].best for row in table.rows]


def test_best_is_the_smallest_among_rows_that_balance():
    table = case_table(rows(peak_torque=[2.0, 1.5, 0.5], max_relative_residual=[1e-16, 1e-15, 0.3], OK=[10, 10, 10]))
    assert marks(table, "peak |τ|") == [False, True, False]  # c has the smallest peak but does not balance
    assert marks(table, "OK") == [False, False, False]  # every row ties: nothing marked
    assert marks(table, "max rel. residual") == [True, False, False]


def test_failed_and_skipped_rows_are_never_best():
    frame = rows(peak_torque=[2.0, float("nan"), 3.0], OK=[5, 0, 5])
    frame.loc[1, "run_status"] = "failed"
    table = case_table(frame)
    assert marks(table, "peak |τ|") == [True, False, False]


def test_a_row_that_answers_fewer_instances_is_never_best_and_a_skipped_row_has_no_numbers():
    """Issue 36: a method that answers 4 of 5 instances with a lower peak is not better than the ones that answer all."""
    frame = pd.DataFrame(
        {"distributor": ["a", "b", "c", "d"], "run_status": ["ran", "ran", "ran", "skipped"], "load": [0, 0, 0, 0],
         "peak_torque": [2.0, 1.0, 3.0, 0.5], "OK": [5, 4, 5, 0]}
    )  # fmt: skip
    table = case_table(frame)
    assert marks(table, "peak |τ|") == [True, False, False, False]
    skipped = {heading: cell.text for heading, cell in zip(table.headings, table.rows[3])}
    assert skipped["OK"] == "–" and skipped["peak |τ|"] == "–"


def test_loads_combine_by_the_declared_rule():
    frame = pd.DataFrame(
        {
            "distributor": ["a", "a"],
            "run_status": ["ran", "ran"],
            "load": [0, 1],
            "peak_torque": [1.0, 3.0],
            "rms_torque": [1.0, 2.0],
            "OK": [4, 5],
        }
    )
    table = case_table(frame)
    row = {heading: cell.text for heading, cell in zip(table.headings, table.rows[0])}
    assert row["peak |τ|"] == "3" and row["RMS τ"] == "1.5" and row["OK"] == "9"


def test_format_value():
    assert format_value(float("nan")) == "–" and format_value(None) == "–"
    assert format_value(3) == "3" and format_value(2.0) == "2"
    assert format_value(math.pi) == "3.142" and format_value(1.23456e-12) == "1.235e-12"
    assert format_value("<b>") == "<b>"  # escaping is the template's job, tested in the browser


def test_rows_outside_the_limits_are_never_best():
    frame = rows(peak_torque=[5.0, 1.0, 7.0], within_limits_all=[True, False, True], max_relative_residual=[1e-16] * 3)
    table = case_table(frame)
    assert marks(table, "peak |τ|") == [True, False, False]  # b's peak is smallest, by leaving the limits
    read_back = rows(peak_torque=[5.0, 1.0, 7.0], within_limits_all=["True", "False", "True"])  # as CSV text
    assert marks(case_table(read_back), "peak |τ|") == [True, False, False]
    over_loads = pd.DataFrame({
        "distributor": ["a", "a", "b", "b", "c", "c"], "run_status": ["ran"] * 6, "load": [0, 1] * 3,
        "peak_torque": [1.0, 1.0, 2.0, 2.0, 3.0, 3.0], "within_limits_all": [True, False, True, True, True, True],
    })  # fmt: skip
    assert marks(case_table(over_loads), "peak |τ|") == [False, True, False]  # a leaves them on one load: out
