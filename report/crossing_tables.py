"""A path's singularity crossings as the report tabulates them: one row per crossing, or, past a few dozen, one row
per group of chains.

Read from the case's metadata (every crossing: its set, name, kind and s) and ``crossings.csv`` (per distributor,
the peak torque within each crossing's band and away from every band; written for paths with at most 20 crossings).
The crossings are numbered in path order, as the figures number them where their names are too long to letter
(:func:`crossing_marks`' ``crossing_tag``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import pandas as pd

from report.tables import Cell, Table, format_value, sort_key

MAX_LISTED_CROSSINGS = 24
"""A path with more crossings than this gets them grouped by the chains their sets hold, not listed."""


def ordered_crossings(meta: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The case's crossings in path order (their numbers are the positions here, from 1)."""
    return sorted(meta.get("crossings", []), key=lambda crossing: float(crossing["s"]))


def _chains_of(tag: str, actuators: list[str]) -> str:
    """The chains a set ('1-4-7') holds, by the 'chain.joint' prefixes of its actuators ('' where they have none)."""
    members = [int(part) - 1 for part in str(tag).split("-") if part]
    chains = [actuators[m].split(".", 1)[0] for m in members if 0 <= m < len(actuators) and "." in actuators[m]]
    return ", ".join(dict.fromkeys(chains))


def crossing_table(meta: Mapping[str, Any], rows: pd.DataFrame) -> Table | None:
    """The table of a path's crossings: per crossing its number, name, set, kind and s, and each distributor's peak
    torque within its band (the column heading gives the peak away from every band); grouped by chains past
    :data:`MAX_LISTED_CROSSINGS`. None for a path without crossings."""
    crossings = ordered_crossings(meta)
    if not crossings:
        return None
    if len(crossings) > MAX_LISTED_CROSSINGS:
        return _grouped(crossings, list(meta.get("actuators", [])))
    names = list(dict.fromkeys(rows["distributor"])) if not rows.empty else []
    near: dict[tuple[str, str], dict[str, Any]] = {}
    away: dict[str, Any] = {}
    for record in rows.to_dict("records"):
        near.setdefault((str(record["crossing"]), str(record["set"])), {})[record["distributor"]] = record["band_peak"]
        away[record["distributor"]] = record["away_peak"]
    headings = ["#", "crossing", "set", "kind", "s"] + [f"{name}: peak near it (away {format_value(away[name])})" for name in names]
    table_rows = []
    for number, crossing in enumerate(crossings, start=1):
        peaks = near.get((str(crossing["case"]), str(crossing["set"])), {})
        values = [number, crossing["case"], crossing["set"], crossing["kind"], float(crossing["s"])] + [peaks.get(n) for n in names]
        table_rows.append([Cell(format_value(value), sort_key(value)) for value in values])
    return Table(headings, table_rows)


def _grouped(crossings: list[dict[str, Any]], actuators: list[str]) -> Table:
    """Many crossings, one row per group of chains the crossed sets hold: how many, of which kind, where along s."""
    frame = pd.DataFrame(crossings)
    frame["chains"] = [_chains_of(tag, actuators) or "–" for tag in frame["set"]]
    rows = []
    for chains, group in frame.groupby("chains", sort=False):
        values = [
            chains,
            len(group),
            int((group["kind"] == "static").sum()),
            int((group["kind"] == "kinematic").sum()),
            group["set"].nunique(),
            float(group["s"].min()),
            float(group["s"].max()),
        ]
        rows.append([Cell(format_value(value), sort_key(value)) for value in values])
    rows.sort(key=lambda row: -float(row[1].sort))
    headings = ["chains in the crossed set", "crossings", "static", "kinematic", "sets", "first s", "last s"]
    return Table(headings, rows)
