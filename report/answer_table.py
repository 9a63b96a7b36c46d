"""The table each case section opens with: which method gives the lowest peak within the limits, and how fast it is.

One row per distributor, combined over the case's loads, from ``summary.csv``. Its coverage counts the instances it
answers within the constraints: OK, less those outside the limits or a friction cone (``limit_violations``,
``cone_violations``; for a row that breaks both at one point this undercounts, and such a row never ranks). A row
*ranks* only if it ran, covers as many instances as the most complete row, balances the load (no UNBALANCED
instance, largest relative residual ≤ :data:`~report.tables.BALANCED`) and keeps the limits and cones at every
answer (``within_limits_all``); the ranked rows are ordered by their peak |τ|, the others follow with the reason.
The gap is the peak over the run's lower bound with the case's own constraints (``gap_peak_worst``: ``min-max``, or
``min-max-socp`` with cones).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from report.tables import BALANCED, Cell, Table, format_value, sort_key

HEADINGS = [
    "rank",
    "distributor",
    "answered within the constraints / instances",
    "peak |τ|",
    "peak / constrained bound (worst)",
    "µs per instance (batch)",
    "µs per call (prepared)",
    "why it does not rank",
]


def _combined(rows: pd.DataFrame) -> pd.DataFrame:
    """Per distributor over the case's loads: what the answer table shows."""
    ran = rows[rows["run_status"] == "ran"]

    def column(group: pd.DataFrame, name: str, how: str) -> float:
        if name not in group:
            return np.nan
        values = group[name].to_numpy(dtype=float)
        if not np.isfinite(values).any():
            return np.nan
        return float({"max": np.nanmax, "mean": np.nanmean, "sum": np.nansum}[how](values))

    records = []
    for name, group in ran.groupby("distributor", sort=False):
        within = group["within_limits_all"].astype(str).str.lower().eq("true").all() if "within_limits_all" in group else True
        records.append(
            {
                "distributor": name,
                "ok": max(
                    column(group, "OK", "sum")
                    - np.nan_to_num(column(group, "limit_violations", "sum"))
                    - np.nan_to_num(column(group, "cone_violations", "sum")),
                    0.0,
                ),
                "instances": column(group, "points", "sum"),
                "unbalanced": column(group, "UNBALANCED", "sum"),
                "residual": column(group, "max_relative_residual", "max"),
                "within": bool(within),
                "peak": column(group, "peak_torque", "max"),
                "gap": column(group, "gap_peak_worst", "max"),
                "batch": column(group, "us_per_instance", "mean"),
                "prepared": column(group, "prepared_us", "mean"),
            }
        )
    return pd.DataFrame(records)


def _reason(record: dict[str, Any], most: float) -> str:
    """Why a row does not rank ('' where it does)."""
    reasons = []
    if not record["ok"] >= most:
        reasons.append(f"answers {format_value(record['ok'])} within the constraints, the most complete row {format_value(most)}")
    if record["unbalanced"] > 0 or record["residual"] > BALANCED:
        reasons.append("does not balance the load")
    if not record["within"]:
        reasons.append("leaves the limits or the friction cones")
    return "; ".join(reasons)


def answer_table(rows: pd.DataFrame) -> Table | None:
    """The answer-first table of one case's summary rows (None where no row ran)."""
    combined = _combined(rows)
    if combined.empty:
        return None
    most = float(combined["ok"].max())
    combined["reason"] = [_reason(record, most) for record in combined.to_dict("records")]
    combined["ranks"] = (combined["reason"] == "") & (combined["ok"] > 0)
    combined = combined.sort_values(["ranks", "peak"], ascending=[False, True], na_position="last", kind="stable")
    table_rows, rank = [], 0
    for record in combined.to_dict("records"):
        rank += bool(record["ranks"])
        coverage = f"{format_value(record['ok'])} / {format_value(record['instances'])}"
        values: list[Any] = [
            rank if record["ranks"] else None,
            record["distributor"],
            coverage,
            record["peak"],
            record["gap"],
            record["batch"],
            record["prepared"],
            record["reason"] or ("answers nothing" if not record["ok"] > 0 else ""),
        ]
        cells = [Cell(value if isinstance(value, str) else format_value(value), sort_key(value)) for value in values]
        cells[2] = Cell(coverage, sort_key(record["ok"]))
        if record["ranks"] and rank == 1:
            cells[0].best = cells[1].best = cells[3].best = True
        table_rows.append(cells)
    return Table(HEADINGS, table_rows)
