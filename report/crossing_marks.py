"""The crossings of primary-set singularities along a path, marked on a panel of s: lines and letters, or a rug."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from matplotlib.axes import Axes
from matplotlib.collections import LineCollection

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
