"""Fixed layouts for the report's grids of panels: margins in inches, tick labels of bounded width, and tick labels of
logarithmic axes as plain text.

``tight_layout`` lays out every tick label of every panel to measure it, and that cost about 40 % of the path
figures. Their decorations are of bounded size, so fixed room fits them whatever the data.

Matplotlib labels a log axis with mathtext (``$\\mathdefault{10^{-3}}$``), and laying out mathtext (a parser per
label, whose cache holds 50 of them) took a quarter of the time of the report's log–log figures. The same labels
written with Unicode superscripts (10⁻³ and 2×10⁻³) are laid out as ordinary text and look alike.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

import matplotlib.pyplot as plt
from matplotlib.axis import Axis
from matplotlib.ticker import LogFormatterSciNotation

from report.crossings import LABEL_ROW_STEP, letter_rows

TICK_POWER_LIMITS = (-3, 4)
"""Linear axes of panel grids write |values| outside 10⁻³ … 10⁴ with a ×10ᵏ offset: a tick label is then at most
about seven characters wide, which the fixed margins of :func:`grid_margins` leave room for."""


def bounded_tick_labels(axis: plt.Axes, *, both: bool = False) -> None:
    """Keep ``axis``'s y tick labels (and its x tick labels, with ``both``) within seven characters or so (see
    :data:`TICK_POWER_LIMITS`)."""
    for part in (axis.yaxis, axis.xaxis) if both else (axis.yaxis,):
        formatter = part.get_major_formatter()
        if hasattr(formatter, "set_powerlimits"):
            formatter.set_powerlimits(TICK_POWER_LIMITS)


def grid_margins(
    figure: plt.Figure,
    rows: int,
    columns: int,
    *,
    left: float = 0.85,
    right: float = 0.15,
    top: float = 0.7,
    bottom: float = 0.5,
    wspace: float = 0.7,
    hspace: float = 0.45,
) -> None:
    """Place a grid of panels with fixed margins and gaps, given in inches, instead of ``tight_layout``.

    ``tight_layout`` lays out every tick label of every panel to measure it, and that cost about 40 % of the
    path figures. Their decorations are of bounded size: one line of title per panel and of suptitle, tick labels of
    at most about seven characters (:func:`bounded_tick_labels`), the y label on the left and the x label below;
    so fixed room fits them, whatever the data.
    """
    width, height = figure.get_size_inches()
    panel_width = (width - left - right - (columns - 1) * wspace) / columns
    panel_height = (height - top - bottom - (rows - 1) * hspace) / rows
    figure.subplots_adjust(
        left=left / width,
        right=1 - right / width,
        bottom=bottom / height,
        top=1 - top / height,
        wspace=wspace / panel_width,
        hspace=hspace / panel_height,
    )


def letter_rise(meta: Mapping[str, Any], panel_height: float) -> float:
    """Inches the crossing letters above a panel ``panel_height`` inches high need beyond its title's pad (the first
    row of letters sits in the pad)."""
    return LABEL_ROW_STEP * panel_height * max(letter_rows(meta) - 1, 0)


SUPERSCRIPTS = str.maketrans("0123456789-−+.", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁻⁺·")
"""Digits, signs and the point in superscript (DejaVu Sans, matplotlib's default font, has them all)."""

_MATHTEXT_POWER = re.compile(r"^\$\\mathdefault\{(?:(?P<mantissa>[^\\{}]+)\\times)?(?P<base>\d+)\^\{(?P<exponent>[^{}]+)\}\}\$$")
_MATHTEXT_PLAIN = re.compile(r"^\$\\mathdefault\{(?P<text>[^\\{}$]*)\}\$$")


def plain_text(label: str) -> str:
    """Matplotlib's mathtext label of a log tick as plain text; any other label unchanged.

    Examples
    --------
    >>> plain_text(r"$\\mathdefault{10^{-3}}$")
    '10⁻³'
    >>> plain_text(r"$\\mathdefault{2\\times10^{5}}$")
    '2×10⁵'
    """
    power = _MATHTEXT_POWER.match(label)
    if power is not None:
        mantissa = f"{power['mantissa']}×" if power["mantissa"] else ""
        return f"{mantissa}{power['base']}{power['exponent'].translate(SUPERSCRIPTS)}"
    plain = _MATHTEXT_PLAIN.match(label)
    return plain["text"] if plain is not None else label


class PlainLogFormatter(LogFormatterSciNotation):
    """:class:`matplotlib.ticker.LogFormatterSciNotation` (which ticks get labels, and how) with plain-text labels."""

    def __call__(self, x: float, pos: int | None = None) -> str:
        return plain_text(super().__call__(x, pos))


def plain_log_labels(axis: Axis) -> None:
    """Give a log-scaled ``axis`` plain-text labels, keeping matplotlib's choice of labelled ticks.

    Like the log scale's defaults, minor ticks get labels only where the axis spans few decades.
    """
    axis.set_major_formatter(PlainLogFormatter())
    axis.set_minor_formatter(PlainLogFormatter(labelOnlyBase=False))
