"""Tick labels of logarithmic axes as plain text: 10⁻³ and 2×10⁻³ instead of mathtext.

Matplotlib labels a log axis with mathtext (``$\\mathdefault{10^{-3}}$``), and laying out mathtext (a parser per
label, whose cache holds 50 of them) took a quarter of the time of the report's log–log figures. The same labels
written with Unicode superscripts are laid out as ordinary text and look alike.
"""

from __future__ import annotations

import re

from matplotlib.axis import Axis
from matplotlib.ticker import LogFormatterSciNotation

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
