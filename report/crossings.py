"""A path's singularity crossings as the report shows them: marks on the panels of s (dotted lines and letters, or a
rug of ticks), and the section's table (one row per crossing, or, past a few dozen, one row per group of chains).

The table reads the case's metadata (every crossing: its set, name, kind and s) and ``crossings.csv`` (per
distributor, the peak torque within each crossing's band and away from every band; written for paths with at most 20
crossings). The crossings are numbered in path order, as the panels number them where their names are too long to
letter (:func:`crossing_tag`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import pandas as pd
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection

from report.tables import Cell, Table, format_value, sort_key

CROSSING_LABEL_GAP = 0.04
"""Crossings closer than this (in s) get their letters on alternate rows, so that no two overprint."""


def crossing_label_rows(positions: Sequence[float], gap: float = CROSSING_LABEL_GAP) -> list[int]:
    """The row (0, 1, …) of each crossing's letter: the lowest row whose last letter is at least ``gap`` away."""
    rows: list[int] = []
    last: dict[int, float] = {}
    for position in positions:
        row = 0
        while row in last and abs(position - last[row]) < gap:
            row += 1
        last[row] = position
        rows.append(row)
    return rows


MAX_LABELLED_CROSSINGS = 24
"""A path with more crossings than this gets them as a rug of short ticks along the s axis, unlabelled (they are listed
in the section's crossings table): hundreds of full-height lines and letters would hide the curves, and cost seconds
to draw."""


def mark_crossings(axis: Axes, meta: Mapping[str, Any], *, labels: bool = True) -> None:
    """Each crossing of a primary set's static singularity as a dotted vertical line, lettered on top of the panel.

    All lines are one collection, drawn in (data, axes-fraction) coordinates so
    that they leave the panel's limits alone. Past
    :data:`MAX_LABELLED_CROSSINGS` they shrink to unlabelled ticks at the bottom.
    """
    crossings = sorted(meta.get("crossings", []), key=lambda crossing: crossing["s"])
    if not crossings:
        return
    positions = [float(crossing["s"]) for crossing in crossings]
    many = len(crossings) > MAX_LABELLED_CROSSINGS
    top = 0.05 if many else 1.0
    lines = LineCollection(
        [[(position, 0.0), (position, top)] for position in positions],
        colors="0.5",
        linestyles="-" if many else ":",
        linewidths=0.6 if many else 0.9,
        transform=axis.get_xaxis_transform(),
    )
    axis.add_collection(lines, autolim=False)
    if many or not labels:
        return
    for number, (crossing, row) in enumerate(zip(crossings, crossing_label_rows(positions)), start=1):
        axis.annotate(
            crossing_tag(crossing, number),
            (crossing["s"], 1.0 + LABEL_ROW_STEP * row),
            xycoords=("data", "axes fraction"),
            ha="center",
            va="bottom",
            fontsize=8,
            color="0.3",
        )


MAX_TAG_LENGTH = 3
"""A crossing's name up to this long (Table I's letters) marks it on the panel; a longer one (a URDF set's chains and
joints) is replaced by its number in path order, which the section's crossings table lists beside the name."""


def crossing_tag(crossing: Mapping[str, Any], number: int) -> str:
    """What marks a crossing on a panel: its name, or its number in path order (1-based) where the name is long."""
    name = str(crossing["case"])
    return name if len(name) <= MAX_TAG_LENGTH else str(number)


LABEL_ROW_STEP = 0.07
"""Rows of crossing letters are this fraction of the panel's height apart."""


def letter_rows(meta: Mapping[str, Any]) -> int:
    """How many rows of crossing letters :func:`mark_crossings` puts above a labelled panel (0 for none, or a rug)."""
    crossings = meta.get("crossings", [])
    if not crossings or len(crossings) > MAX_LABELLED_CROSSINGS:
        return 0
    return 1 + max(crossing_label_rows(sorted(float(crossing["s"]) for crossing in crossings)))


def crossings_note(meta: Mapping[str, Any]) -> str:
    """What a path figure's title adds about its crossings: nothing, or how many are ticked unlabelled."""
    count = len(meta.get("crossings", []))
    return f"; {count} crossings ticked on the s axis" if count > MAX_LABELLED_CROSSINGS else ""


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
