"""The report's tables: cells with their sort keys and best marks, built from the run's CSV files.

Which columns a case table shows, their headings, how a case's loads combine
and which direction is best all come from the run's ``summary_columns.json``
(:class:`run_format.Schema`; :data:`run_format.columns.SUMMARY` for runs
written before it existed), so a metric added to a run appears here without
a change to this module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from run_format import Schema
from run_format.columns import PERF, SUMMARY

NAME_COLUMNS = ("distributor", "run_status")
"""The columns that say which row is which: never behind the 'all columns' toggle."""

BALANCED = 1e-6
"""Rows whose largest relative residual exceeds this do not balance the load and are never marked best."""


def format_value(value: Any) -> str:
    """A number in 4 significant digits (integers as they are), '–' for a missing value."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if isinstance(value, bool | np.bool_):
        return str(value)
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        if float(value).is_integer() and abs(value) < 1e15:
            return str(int(value))
        return f"{value:.4g}"
    return str(value)


@dataclass
class Cell:
    """A table cell: its text, the key it sorts by, and whether it is the best in its column."""

    text: str
    sort: str
    best: bool = False


@dataclass
class Table:
    """Headings and rows of cells, for the template."""

    headings: list[str]
    rows: list[list[Cell]]
    caption: str = ""
    extra: list[bool] = field(default_factory=list)
    """Per column: hidden until the reader asks for all columns (empty: every column shown)."""


@dataclass
class Section:
    """One case of the report: its table, figures, notes and crossings."""

    name: str
    description: str
    mechanism: str
    figure: str
    table: Table
    images: list[tuple[str, str]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    crossings: Table | None = None
    answer: Table | None = None
    """The answer-first table (:mod:`report.answer_table`): the fair ranking, coverage, peak, gap and latency."""
    curves: list[tuple[str, str, str]] = field(default_factory=list)
    transitions: Table | None = None
    """The transition metrics per method (:mod:`report.transitions`), for a path whose contacts follow a schedule."""
    leaving: list[str] = field(default_factory=list)
    """Distributors that leave the limits somewhere in this case (never marked best, serve no share of a workspace)."""


def is_true(value: Any) -> bool:
    """A boolean cell read back from CSV (True, 'True', 1), False for anything else, missing included."""
    return value is True or value == 1 or str(value).strip().lower() == "true"


def sort_key(value: Any) -> str:
    if isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool):
        return "" if math.isnan(float(value)) else repr(float(value))
    return str(value)


def case_table(rows: pd.DataFrame, schema: Schema = SUMMARY) -> Table:
    """One row per distributor (combined over loads), best value per column marked among the rows that rank: they ran,
    answer (OK) as many instances as the row that answers most (so that peaks are compared over the same coverage),
    balance the load and stay within the limits and cones (``within_limits_all``). A skipped pair's numbers are empty.

    The columns are those of ``schema`` that declare how loads combine, in its
    order. A column is marked only where the eligible rows differ.
    """
    aggregate = {column.name: column.aggregation for column in schema if column.aggregation}
    lower = {column.name for column in schema if column.better == "lower"}
    higher = {column.name for column in schema if column.better == "higher"}
    columns = [column for column in aggregate if column in rows and rows[column].notna().any()]
    flags = [column.name for column in schema if column.dtype == "bool" and column.name in rows]
    rows = rows.assign(**{name: rows[name].map(lambda value: value if pd.isna(value) else is_true(value)) for name in flags})
    grouped = rows.groupby("distributor", sort=False)
    combined = grouped.agg({column: aggregate[column] for column in columns}).reset_index()
    combined.insert(1, "run_status", grouped["run_status"].agg(lambda values: "/".join(sorted(set(values)))).to_numpy())
    eligible = combined["run_status"].str.contains("ran").to_numpy().copy()
    for column in columns:  # a skipped pair has no numbers: not zeros, not "within limits"
        kept = combined[column] if combined[column].dtype.kind == "f" else combined[column].astype(object)
        combined[column] = kept.where(eligible, np.nan)
    if "OK" in combined:  # coverage: only rows that answer as many instances as the most complete one rank
        answered = combined["OK"].to_numpy(dtype=float)
        most = np.nanmax(np.where(eligible, answered, np.nan)) if eligible.any() else np.nan
        eligible &= answered >= most
    if "max_relative_residual" in combined:
        eligible &= ~(combined["max_relative_residual"].to_numpy(dtype=float) > BALANCED)
    if "within_limits_all" in combined:  # an answer outside the limits solves another problem: it never ranks best
        eligible &= combined["within_limits_all"].map(is_true).to_numpy(dtype=bool)
    best: dict[str, float] = {}
    for column in columns:
        values = combined[column].to_numpy(dtype=float)[eligible]
        values = values[np.isfinite(values)]
        # a column where every eligible row ties says nothing: nothing is marked
        if values.size > 1 and values.min() != values.max() and (column in lower or column in higher):
            best[column] = values.min() if column in lower else values.max()
    shown = ["distributor", "run_status", *columns]
    table_rows = []
    for position, record in enumerate(combined.to_dict("records")):
        cells = []
        for column in shown:
            value = record[column]
            is_best = bool(
                column in best
                and eligible[position]
                and isinstance(value, float | int | np.floating | np.integer)
                and np.isfinite(value)
                and np.isclose(value, best[column], rtol=1e-9, atol=0)
            )
            cells.append(Cell(format_value(value), sort_key(value), is_best))
        table_rows.append(cells)
    headings = [schema[column].title if column in schema else column for column in shown]
    keyed = any(column.key for column in schema)  # a run written before columns were marked key shows them all
    # the row's name and whether it ran are always shown: numbers without their method's name say nothing
    extra = [keyed and column in schema and not schema[column].key and column not in NAME_COLUMNS for column in shown]
    return Table(headings, table_rows, extra=extra)


def frame_table(frame: pd.DataFrame, columns: list[str], headings: list[str] | None = None) -> Table:
    """A plain sortable table of ``columns`` of ``frame``."""
    rows = [
        [Cell(format_value(record[column]), sort_key(record[column])) for column in columns] for record in frame.to_dict("records")
    ]
    return Table(headings or columns, rows)


def reliability_table(summary: pd.DataFrame) -> Table | None:
    """Per solver-backed distributor over the whole run: success rate and "correct when it said solved".

    Success: OK, or INFEASIBLE (a proven verdict), over the instances that
    reached the solver (not INVALID or SINGULAR). "Said solved" counts the
    instances the backend returned as solved; "correct when it said solved"
    is the share of those that passed the re-check (equilibrium, limits, KKT).
    """
    if "claimed_solved" not in summary:
        return None
    rows = summary[(summary["run_status"] == "ran") & summary["claimed_solved"].notna()]
    if rows.empty:
        return None
    records = []
    for name, group in rows.groupby("distributor", sort=False):
        reached = int((group["points"] - group["INVALID"] - group["SINGULAR"]).sum())
        said = int(group["claimed_solved"].sum())
        correct = float((group["claimed_solved"] * group["correct_when_claimed"].fillna(0)).sum())
        records.append(
            {
                "distributor": name,
                "reached": reached,
                "OK": int(group["OK"].sum()),
                "INFEASIBLE": int(group["INFEASIBLE"].sum()),
                "FAILED": int(group["FAILED"].sum()),
                "timeouts": int(group["timeouts"].sum()),
                "success": (group["OK"].sum() + group["INFEASIBLE"].sum()) / reached if reached else np.nan,
                "said_solved": said,
                "correct_when_said": correct / said if said else np.nan,
            }
        )
    frame = pd.DataFrame(records)
    return frame_table(
        frame,
        list(frame.columns),
        [
            "distributor",
            "instances reaching the solver",
            "OK",
            "infeasible",
            "failed",
            "timeouts",
            "success rate",
            "said solved",
            "correct when it said solved",
        ],
    )


PERF_TEXT = PERF.text_columns


def speed_table(perf: pd.DataFrame) -> Table:
    """The rows of ``perf.csv`` that have a heading: ns per instance (median, quartiles), instances per second, baseline,
    ratio, target (columns missing from older files are left out)."""
    kept = [column for column in PERF if column.heading and column.name in perf]
    return frame_table(perf, [column.name for column in kept], [column.title for column in kept])
