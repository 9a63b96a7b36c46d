"""Peak |τ| over a case's grid, one map per distributor, drawn as one mosaic: a single matplotlib axes holds every
panel, each placed at its own offset, with its frame, title and outer ticks drawn as plain artists.

A figure of 14–22 panels as as many axes spent about 40 % of its time creating them and drawing their tick
machinery, which shows nothing on the inner panels; the mosaic draws the same maps, curves and paths, with ticks on
the outer panels only, in fixed margins given in inches (no layout search).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from matplotlib import patheffects
from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import LogNorm
from matplotlib.font_manager import FontProperties
from matplotlib.ticker import MaxNLocator
from matplotlib.transforms import Bbox, TransformedBbox

from report.figures import LINE_STYLES, OKABE_ITO, literal, plt, to_data_uri
from report.panel_layout import plain_log_labels

PANEL_INCHES = (3.4, 3.0)
"""Room for one panel in the figure, width × height (the figure grows with the panels)."""

MARGINS = {"left": 0.75, "right": 1.25, "top": 0.75, "bottom": 0.6}
"""Inches around the mosaic: tick labels and the y label on the left, the colour bar on the right, the suptitle on
top, tick labels and the x label below."""

GAP_INCHES = 0.3
"""Inches between two panels side by side (no inner ticks); between rows, the titles' lines add to it."""

TITLE_LINE_INCHES = 0.17
"""Height of one line of a panel's 9-point title."""

TICK_INCHES = 3.5 / 72
"""Length of a tick mark (matplotlib's default, 3.5 points)."""


@dataclass(frozen=True)
class Mosaic:
    """Where the panels go: panel k's data (x, y) is drawn at (x + dx[k], y + dy[k]) in the mosaic's coordinates."""

    extent: tuple[float, float, float, float]  # the grid's cell edges: x0, x1, y0, y1
    columns: int
    dx: np.ndarray
    dy: np.ndarray
    scale: float  # inches per data unit
    size: tuple[float, float]  # the mosaic's width and height in data units
    left: float  # inches from the figure's left edge to the mosaic's
    right: float  # inches from the mosaic's left edge to the right end of its panels and titles
    x_ticks: np.ndarray  # tick values along x and y of every panel (in the grid's own coordinates)
    y_ticks: np.ndarray
    y_label_inches: float  # from a panel's left edge to the right of its y label

    def frame(self, index: int) -> np.ndarray:
        """Panel ``index``'s frame as a closed polyline in the mosaic's coordinates."""
        x0, x1, y0, y1 = self.extent
        corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])
        return corners + [self.dx[index], self.dy[index]]


def cell_edges(axis: np.ndarray) -> tuple[float, float]:
    """The outer cell edges of a grid axis of cell centres (what ``pcolormesh(shading='auto')`` draws to)."""
    if axis.size == 1:
        return float(axis[0]) - 0.5, float(axis[0]) + 0.5
    return float(axis[0] - 0.5 * (axis[1] - axis[0])), float(axis[-1] + 0.5 * (axis[-1] - axis[-2]))


_MEASURE = RendererAgg(8, 8, 72)
"""A renderer at 72 dpi, to measure text in points before the figure exists."""


@functools.lru_cache(maxsize=4096)  # the same names and tick labels recur in every figure of a report
def text_inches(text: str, size: float) -> float:
    """The width in inches of ``text`` (its longest line) at ``size`` points in matplotlib's default font."""
    font = FontProperties(size=size)
    return max(_MEASURE.get_text_width_height_descent(line, font, ismath=False)[0] for line in text.split("\n")) / 72.0


LABEL_HEIGHT_INCHES = 9 / 72 * 1.2
"""Height of a 9-point tick label, with its line spacing."""


def fitting_ticks(low: float, high: float, scale: float, room: Callable[[str], float]) -> np.ndarray:
    """Tick values in [low, high], as many as 5 bins give but no more than fit: consecutive labels ``room(label)``
    inches long (their width along x, their height along y) stay 0.08 inch apart at ``scale`` inches per unit."""
    for bins in (5, 4, 3, 2, 1):
        values = _ticks(low, high, bins)
        if len(values) < 2 or max(room(tick_label(value)) for value in values) + 0.08 <= (values[1] - values[0]) * scale:
            return values
    return values[:1]


def plan_mosaic(
    x_axis: np.ndarray, y_axis: np.ndarray, titles: list[str], columns: int, suptitle: str
) -> tuple[Mosaic, plt.Figure]:
    """The figure, its one axes and the panels' offsets: equal scales on x and y, as large as the figure's nominal
    room (:data:`PANEL_INCHES` per panel) allows. The figure's height is then cut to what the mosaic uses; its width
    grows where the panels' titles, the y tick labels or the suptitle need more room than the nominal margins."""
    panels, lines = len(titles), max(title.count("\n") + 1 for title in titles)
    rows = max(int(np.ceil(panels / columns)), 1)
    x0, x1 = cell_edges(x_axis)
    y0, y1 = cell_edges(y_axis)
    width, height = max(x1 - x0, 1e-300), max(y1 - y0, 1e-300)
    nominal_width, nominal_height = PANEL_INCHES[0] * columns, PANEL_INCHES[1] * rows
    row_gap = GAP_INCHES + TITLE_LINE_INCHES * lines
    above = MARGINS["top"] + TITLE_LINE_INCHES * lines  # the suptitle, and the top row's titles
    room_x = nominal_width - MARGINS["left"] - MARGINS["right"] - (columns - 1) * GAP_INCHES
    room_y = nominal_height - above - MARGINS["bottom"] - (rows - 1) * row_gap
    scale = min(room_x / (columns * width), room_y / (rows * height))
    widest = max(text_inches(title, 9) for title in titles)
    column_gap = max(GAP_INCHES, widest + 0.15 - width * scale)  # titles wider than their panels stay apart
    step_x, step_y = width + column_gap / scale, height + row_gap / scale
    index = np.arange(panels)
    dx = (index % columns) * step_x - x0
    dy = (rows - 1 - index // columns) * step_y - y0
    size = ((columns - 1) * step_x + width, (rows - 1) * step_y + height)
    x_ticks = fitting_ticks(x0, x1, scale, lambda label: text_inches(label, 9))
    y_ticks = fitting_ticks(y0, y1, scale, lambda label: LABEL_HEIGHT_INCHES)
    y_label = 1.6 * TICK_INCHES + max((text_inches(tick_label(value), 9) for value in y_ticks), default=0.0) + 0.08
    left = max(MARGINS["left"], y_label + 0.2)  # the y label is 8 points high, rotated
    right = max(size[0] * scale, ((columns - 1) * step_x + 0.5 * width) * scale + 0.5 * widest)
    figure_width = max(nominal_width, left + right + MARGINS["right"], text_inches(suptitle, 10) + 0.3)
    figure_height = above + size[1] * scale + MARGINS["bottom"]
    figure = plt.figure(figsize=(figure_width, figure_height))
    rectangle = (left / figure_width, MARGINS["bottom"] / figure_height)
    axis = figure.add_axes((*rectangle, size[0] * scale / figure_width, size[1] * scale / figure_height))
    axis.set_axis_off()
    axis.set_xlim(0.0, size[0])
    axis.set_ylim(0.0, size[1])
    return Mosaic((x0, x1, y0, y1), columns, dx, dy, scale, size, left, right, x_ticks, y_ticks, y_label), figure


def _outer_ticks(axis: plt.Axes, mosaic: Mosaic, index: int, names: list[str], coordinates: Sequence[str]) -> None:
    """Ticks, tick labels and axis labels of panel ``index`` where it is the lowest of its column or the first of its row."""
    x0, x1, y0, y1 = mosaic.extent
    tick = TICK_INCHES / mosaic.scale
    marks = []
    if index + mosaic.columns >= len(names):  # the lowest panel of its column: x ticks below it
        bottom = y0 + mosaic.dy[index]
        for value in mosaic.x_ticks:
            x = value + mosaic.dx[index]
            marks.append([[x, bottom], [x, bottom - tick]])
            axis.text(x, bottom - 1.6 * tick, tick_label(value), ha="center", va="top", fontsize=9, clip_on=False)
        axis.text(
            0.5 * (x0 + x1) + mosaic.dx[index],
            bottom - 6.0 * tick,
            literal(coordinates[0]),
            ha="center",
            va="top",
            fontsize=8,
            clip_on=False,
        )
    if index % mosaic.columns == 0:  # the first panel of its row: y ticks left of it
        left = x0 + mosaic.dx[index]
        for value in mosaic.y_ticks:
            y = value + mosaic.dy[index]
            marks.append([[left, y], [left - tick, y]])
            axis.text(left - 1.6 * tick, y, tick_label(value), ha="right", va="center", fontsize=9, clip_on=False)
        axis.text(
            left - mosaic.y_label_inches / mosaic.scale,
            0.5 * (y0 + y1) + mosaic.dy[index],
            literal(coordinates[1]),
            ha="right",
            va="center",
            rotation=90,
            fontsize=8,
            clip_on=False,
        )
    if marks:
        axis.add_collection(LineCollection(marks, colors="black", linewidths=0.8, clip_on=False), autolim=False)


def _ticks(low: float, high: float, bins: int) -> np.ndarray:
    values = MaxNLocator(nbins=bins, steps=[1, 2, 2.5, 5, 10]).tick_values(low, high)
    return values[(values >= low - 1e-9 * (high - low)) & (values <= high + 1e-9 * (high - low))]


def tick_label(value: float) -> str:
    """A tick's label: the value to 12 significant digits, as short as it goes, with a true minus sign."""
    text = f"{float(f'{value:.12g}'):g}"
    return "0" if text == "-0" else text.replace("-", "−")


def _clipped_to(artist: Any, axis: plt.Axes, mosaic: Mosaic, index: int) -> Any:
    """``artist`` drawn only inside panel ``index`` (as a panel's own axes would clip it)."""
    x0, x1, y0, y1 = mosaic.extent
    box = Bbox([[x0 + mosaic.dx[index], y0 + mosaic.dy[index]], [x1 + mosaic.dx[index], y1 + mosaic.dy[index]]])
    artist.set_clip_box(TransformedBbox(box, axis.transData))
    return artist


def is_evenly_spaced(axis: np.ndarray) -> bool:
    """Whether a grid axis of cell centres has equal steps (to 10⁻⁹ of the step): its cells are then an image's pixels."""
    if axis.size < 3:
        return True
    steps = np.diff(axis)
    return bool(np.all(np.abs(steps - steps[0]) <= 1e-9 * abs(steps[0])))


def _cells(
    axis: plt.Axes,
    mosaic: Mosaic,
    index: int,
    x_axis: np.ndarray,
    y_axis: np.ndarray,
    values: np.ndarray,
    norm: LogNorm,
    evenly_spaced: bool,
) -> Any:
    """Panel ``index``'s coloured cells: an image on an evenly spaced grid (no cell edges to compute, no
    quadrilaterals to draw: the run's 17 heat maps 1.08× faster), else a mesh; both blank where ``values`` is NaN."""
    dx, dy = mosaic.dx[index], mosaic.dy[index]
    if not evenly_spaced:
        return axis.pcolormesh(x_axis + dx, y_axis + dy, values, norm=norm, cmap="viridis", shading="auto")
    x0, x1, y0, y1 = mosaic.extent
    return axis.imshow(
        values,
        norm=norm,
        cmap="viridis",
        origin="lower",
        extent=(x0 + dx, x1 + dx, y0 + dy, y1 + dy),
        interpolation="nearest",
        aspect="auto",
    )


def singular_curves(
    axis: plt.Axes, meta: Mapping[str, Any], analysis: pd.DataFrame, x_axis: np.ndarray, y_axis: np.ndarray
) -> list[tuple[list[np.ndarray], Any]]:
    """Draw each set's zero curve of the cleared det Γ_S at (``x_axis``, ``y_axis``), labelled; return the segments."""
    shape = (y_axis.size, x_axis.size)
    traced = []
    for index, label in enumerate(meta["primary_sets"]):
        if f"cleared_det_{label}" not in analysis:  # too many sets to keep their columns (benchmarks.run.prepare)
            continue
        values = analysis[f"cleared_det_{label}"].to_numpy().reshape(shape)
        if not np.isfinite(values).any() or np.nanmin(values) > 0 or np.nanmax(values) < 0:
            continue
        colour = OKABE_ITO[index % len(OKABE_ITO)]
        contour = axis.contour(x_axis, y_axis, values, levels=[0.0], colors=[colour], linewidths=0.8)
        traced.append((list(contour.allsegs[0]), colour))
        axis.clabel(contour, fmt={0.0: meta["singularity_names"].get(label, label)}, fontsize=7, inline=True)
    return traced


def _draw_paths(axis: plt.Axes, mosaic: Mosaic, index: int, paths: Sequence[tuple[str, Sequence[Sequence[float]]]]) -> None:
    """The run's straight paths on this mechanism, in white, on panel ``index``; named on the first panel, from
    their end towards the panel's middle, and paths with the same ends (a path with and without limits) as one."""
    grouped: dict[tuple[float, ...], list[str]] = {}
    for path_name, ends in paths:
        key = tuple(float(value) for point in ends for value in point[:2])
        grouped.setdefault(key, []).append(path_name)
    dx, dy = mosaic.dx[index], mosaic.dy[index]
    for path_index, ((x0, y0, x1, y1), names) in enumerate(grouped.items()):
        style = LINE_STYLES[path_index % len(LINE_STYLES)]
        (line,) = axis.plot([x0 + dx, x1 + dx], [y0 + dy, y1 + dy], color="white", linewidth=1.6, linestyle=style)
        _clipped_to(line, axis, mosaic, index)
        if index == 0:  # towards the panel's middle from the path's end, one name per line
            left, right, bottom, top = mosaic.extent
            side = "right" if x1 > 0.5 * (left + right) else "left"
            level = "top" if y1 > 0.5 * (bottom + top) else "bottom"
            outline = [patheffects.withStroke(linewidth=1.5, foreground="black")]  # readable on white (blank) cells too
            axis.text(
                x1 + dx,
                y1 + dy,
                literal("\n".join(names)),
                color="white",
                fontsize=6,
                ha=side,
                va=level,
                clip_on=False,
                path_effects=outline,
            )


def workspace_heatmaps(
    meta: Mapping[str, Any],
    analysis: pd.DataFrame,
    peaks: Mapping[str, np.ndarray],
    title: str,
    paths: Sequence[tuple[str, Sequence[Sequence[float]]]] = (),
) -> str:
    """Peak |τ| over the grid for each distributor, with every primary set's singular curves drawn on top.

    The curves are the zero sets of the cleared det Γ_S (Table I's conditions
    for the dual arm), labelled with the mechanism's name for each set on the
    first panel (and listed by colour under the figure), as are the run's
    paths on the mechanism: every panel draws the same curves and paths. One
    logarithmic colour scale for all panels, from the 1st to the 99th
    percentile of the peaks.
    """
    x_axis, y_axis = (np.asarray(axis, dtype=np.float64) for axis in meta["grid_axes"])
    shape = (y_axis.size, x_axis.size)
    names = list(peaks) or [""]
    columns = 4 if len(names) > 6 else min(3, len(names))
    stacked = np.concatenate([values[np.isfinite(values) & (values > 0)] for values in peaks.values()]) if peaks else np.zeros(0)
    low, high = (np.percentile(stacked, 1), np.percentile(stacked, 99)) if stacked.size else (1e-3, 1.0)
    norm = LogNorm(vmin=max(low, 1e-12), vmax=max(high, low * 1.0001, 1e-12))
    saturated = bool(stacked.size) and (stacked.min() < norm.vmin or stacked.max() > norm.vmax)
    if saturated:
        title += f" (colours saturate outside {norm.vmin:.3g} … {norm.vmax:.3g}, the 1st–99th percentiles)"
    mosaic, figure = plan_mosaic(x_axis, y_axis, names, columns, title)
    axis = figure.axes[0]
    width, height = figure.get_size_inches()
    inches = (mosaic.size[0] * mosaic.scale, mosaic.size[1] * mosaic.scale)
    mesh, curves = None, []
    evenly_spaced = is_evenly_spaced(x_axis) and is_evenly_spaced(y_axis)
    for index, name in enumerate(peaks):
        dx, dy = mosaic.dx[index], mosaic.dy[index]
        grid = np.asarray(peaks[name], dtype=np.float64).reshape(shape)
        mesh = _cells(axis, mosaic, index, x_axis, y_axis, np.where(grid > 0, grid, np.nan), norm, evenly_spaced)
        if index == 0:
            curves = singular_curves(axis, meta, analysis, x_axis + dx, y_axis + dy)
            curves = [([segment - [dx, dy] for segment in segments], colour) for segments, colour in curves]
        else:  # the same curves, traced once; named on the first panel only (and by colour under the figure)
            for segments, colour in curves:
                moved = [segment + [dx, dy] for segment in segments]
                axis.add_collection(
                    _clipped_to(LineCollection(moved, colors=[colour], linewidths=0.8), axis, mosaic, index), autolim=False
                )
        _draw_paths(axis, mosaic, index, paths)
        top = mosaic.extent[3] + dy + 0.4 * TITLE_LINE_INCHES / mosaic.scale
        axis.text(0.5 * (mosaic.extent[0] + mosaic.extent[1]) + dx, top, name, ha="center", va="bottom", fontsize=9, clip_on=False)
        _outer_ticks(axis, mosaic, index, list(peaks), meta["coordinates"])
    frames = [mosaic.frame(index) for index in range(len(peaks))]
    axis.add_collection(LineCollection(frames, colors="black", linewidths=0.8, clip_on=False), autolim=False)
    if mesh is not None:
        bar_left = (mosaic.left + mosaic.right + 0.2) / width
        bar = figure.add_axes((bar_left, (MARGINS["bottom"] + 0.1 * inches[1]) / height, 0.16 / width, 0.8 * inches[1] / height))
        colorbar = figure.colorbar(mesh, cax=bar, label="peak |τ| (log scale)", extend="both" if saturated else "neither")
        plain_log_labels(colorbar.ax.yaxis)
    figure.suptitle(title, fontsize=10, y=1.0 - 0.3 / height)
    return to_data_uri(figure)
