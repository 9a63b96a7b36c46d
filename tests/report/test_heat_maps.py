"""The heat maps' mosaic: every panel where its offsets say, at equal scales, with its cells' colours at the right
pixels, its ticks at their values, and no title, label or tick reaching into another panel or out of the figure."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import LineCollection, QuadMesh
from matplotlib.colors import LogNorm
from matplotlib.image import AxesImage

from report import figures, heat_maps


def _case(x_span: tuple[float, float], y_span: tuple[float, float], count: int, *, two_lines: bool = False):
    """A grid (31 × 17 cells), one map per distributor whose values grow along x and differ between panels, and a
    singular curve (x = middle) of one primary set."""
    x_axis, y_axis = np.linspace(*x_span, 31), np.linspace(*y_span, 17)
    xx, yy = np.meshgrid(x_axis, y_axis)
    meta = {
        "grid_axes": [x_axis.tolist(), y_axis.tolist()],
        "primary_sets": ["1,2"],
        "singularity_names": {"1,2": "A"},
        "coordinates": ["x", "y"],
    }
    analysis = pd.DataFrame({"cleared_det_1,2": (xx - 0.5 * (x_span[0] + x_span[1])).ravel()})
    names = [f"method-{k}" + ("\n(outside the limits at 3 % of points)" if two_lines and k % 2 else "") for k in range(count)]
    peaks = {name: (1.0 + k + np.arange(xx.size) % 31 / 31.0) for k, name in enumerate(names)}
    return meta, analysis, peaks


def _pixel_box(axis, corners):
    points = axis.transData.transform(corners)
    return points[:, 0].min(), points[:, 0].max(), points[:, 1].min(), points[:, 1].max()


@pytest.mark.parametrize(
    ("x_span", "y_span", "count", "two_lines"),
    [((-2.0, 2.0), (-1.0, 1.0), 14, False), ((0.0, 0.01), (0.0, 0.04), 22, True), ((5.0, 6.0), (-3.0, 3.0), 1, False)],
)
def test_panels_keep_their_scales_colours_and_labels_in_place(drawn, x_span, y_span, count, two_lines):
    meta, analysis, peaks = _case(x_span, y_span, count, two_lines=two_lines)
    heat_maps.workspace_heatmaps(
        meta, analysis, peaks, "a long title " * 8, [("a-path", [[x_span[0], y_span[0]], [x_span[1], y_span[1]]])]
    )
    figure = drawn[0]
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    axis = figure.axes[0]
    x_axis, y_axis = (np.asarray(values) for values in meta["grid_axes"])
    half_x, half_y = 0.5 * (x_axis[1] - x_axis[0]), 0.5 * (y_axis[1] - y_axis[0])
    edges = (x_axis[0] - half_x, x_axis[-1] + half_x, y_axis[0] - half_y, y_axis[-1] + half_y)
    meshes = [child for child in axis.get_children() if isinstance(child, AxesImage)]  # an evenly spaced grid: images
    assert len(meshes) == count and not any(isinstance(child, QuadMesh) for child in axis.get_children())
    image = np.asarray(figure.canvas.buffer_rgba())
    width, height = figure.canvas.get_width_height()
    stacked = np.concatenate(list(peaks.values()))
    norm = LogNorm(np.percentile(stacked, 1), np.percentile(stacked, 99))
    frames = []
    for index, (name, values) in enumerate(peaks.items()):
        corners = np.array([[edges[0], edges[2]], [edges[1], edges[3]]]) + [_mesh_offset(meshes[index], edges)]
        left, right, bottom, top = _pixel_box(axis, corners)
        frames.append((left, right, bottom, top))
        # equal scales: the panel's pixel aspect is the grid's
        assert (right - left) / (top - bottom) == pytest.approx((edges[1] - edges[0]) / (edges[3] - edges[2]), rel=0.02)
        assert 0 <= left and right <= width and 0 <= bottom and top <= height
        # the colour at cell (row 8, column 5) is the colour map's of its value (the image's rows run top-down)
        column, row = 5, 8
        x_pixel = left + (column + 0.5) / 31 * (right - left)
        y_pixel = bottom + (row + 0.5) / 17 * (top - bottom)
        expected = np.array(figures.plt.get_cmap("viridis")(norm(values[row * 31 + column]))[:3]) * 255
        got = image[int(round(height - y_pixel)), int(round(x_pixel)), :3].astype(float)
        assert np.abs(got - expected).max() <= 3, (name, got, expected)
    drawn_frames = [
        child.get_segments()
        for child in axis.collections
        if isinstance(child, LineCollection) and not child.get_clip_on() and len(child.get_segments()[0]) == 5
    ]
    assert len(drawn_frames) == 1 and len(drawn_frames[0]) == count
    for index, outline in enumerate(drawn_frames[0]):  # each frame is drawn around its own map
        left, right, bottom, top = _pixel_box(axis, outline)
        np.testing.assert_allclose([left, right, bottom, top], frames[index], atol=0.5)
    for first in range(count):  # panels apart
        for second in range(first + 1, count):
            a, b = frames[first], frames[second]
            assert min(a[1], b[1]) - max(a[0], b[0]) <= 0 or min(a[3], b[3]) - max(a[2], b[2]) <= 0
    texts = [text for text in axis.texts if text.get_text()]
    boxes = [text.get_window_extent(renderer) for text in texts]
    for text, box in zip(texts, boxes):
        assert box.x0 >= 0 and box.y0 >= 0 and box.x1 <= width and box.y1 <= height, text.get_text()
        if text.get_text() in ("a-path", "A"):
            continue  # the path's and the curve's names are drawn on the first panel, by design
        for frame in frames:  # titles, ticks and labels stay out of every panel
            inside_x = min(box.x1, frame[1]) - max(box.x0, frame[0])
            inside_y = min(box.y1, frame[3]) - max(box.y0, frame[2])
            assert inside_x <= 1 or inside_y <= 1, (text.get_text(), box, frame)
    titles = [box for text, box in zip(texts, boxes) if text.get_text().startswith("method-")]
    assert len(titles) == count
    placed = [(text.get_text(), box) for text, box in zip(texts, boxes) if text.get_text() not in ("a-path", "A")]
    bar = figure.axes[1].get_tightbbox(renderer)  # the colour bar with its ticks and label
    for first in range(len(placed)):  # titles, tick labels and axis labels apart from each other and the colour bar
        a = placed[first][1]
        assert min(a.x1, bar.x1) - max(a.x0, bar.x0) <= 0 or min(a.y1, bar.y1) - max(a.y0, bar.y0) <= 0, placed[first]
        for second in range(first + 1, len(placed)):
            b = placed[second][1]
            assert min(a.x1, b.x1) - max(a.x0, b.x0) <= 0 or min(a.y1, b.y1) - max(a.y0, b.y0) <= 0, (placed[first], placed[second])
    _ticks_sit_at_their_values(axis, texts, frames, edges)
    suptitle = figure._suptitle.get_window_extent(renderer)
    assert suptitle.x0 >= 0 and suptitle.x1 <= width and suptitle.y1 <= height
    assert all(suptitle.y0 >= box.y1 for box in titles)


def _mesh_offset(image, edges):
    """Panel offset (dx, dy) read from its image's own extent (its first cell's lower-left corner)."""
    x0, _, y0, _ = image.get_extent()
    return x0 - edges[0], y0 - edges[2]


def test_an_unevenly_spaced_grid_is_drawn_cell_by_cell(drawn):
    """Cells of unequal widths cannot be an image's pixels: each panel is a mesh on the grid's own cell edges, and
    every cell's colour is its value's."""
    x_axis, y_axis = np.geomspace(1.0, 50.0, 9), np.linspace(-1.0, 1.0, 5)
    xx, _ = np.meshgrid(x_axis, y_axis)
    meta = {"grid_axes": [x_axis.tolist(), y_axis.tolist()], "primary_sets": [], "singularity_names": {}, "coordinates": ["x", "y"]}
    peaks = {"a": 1.0 + np.arange(xx.size, dtype=float), "b": 2.0 + np.arange(xx.size, dtype=float)}
    assert heat_maps.is_evenly_spaced(y_axis) and not heat_maps.is_evenly_spaced(x_axis)
    heat_maps.workspace_heatmaps(meta, pd.DataFrame(index=range(xx.size)), peaks, "uneven")
    figure = drawn[0]
    figure.canvas.draw()
    axis = figure.axes[0]
    meshes = [child for child in axis.get_children() if isinstance(child, QuadMesh)]
    assert len(meshes) == 2 and not any(isinstance(child, AxesImage) for child in axis.get_children())
    image = np.asarray(figure.canvas.buffer_rgba())
    height = figure.canvas.get_width_height()[1]
    norm = meshes[0].norm
    for mesh, values in zip(meshes, peaks.values()):
        corners = mesh.get_coordinates()  # (rows + 1, columns + 1, 2) cell corners, in the mosaic's coordinates
        for row, column in ((1, 5), (2, 6), (3, 7)):  # wide cells, away from the frame
            centre = 0.5 * (corners[row, column] + corners[row + 1, column + 1])
            x_pixel, y_pixel = axis.transData.transform(centre)
            expected = np.array(figures.plt.get_cmap("viridis")(norm(values[row * 9 + column]))[:3]) * 255
            got = image[int(round(height - y_pixel)), int(round(x_pixel)), :3].astype(float)
            assert np.abs(got - expected).max() <= 3, (row, column, got, expected)


def _ticks_sit_at_their_values(axis, texts, frames, edges):
    """Each x tick label is centred on its value's pixel in the panel above it; each y tick label on its value's row."""
    renderer = axis.figure.canvas.get_renderer()
    checked = 0
    for text in texts:
        label = text.get_text().replace("−", "-")
        try:
            value = float(label)
        except ValueError:
            continue
        box = text.get_window_extent(renderer)
        centre_x, centre_y = 0.5 * (box.x0 + box.x1), 0.5 * (box.y0 + box.y1)
        if text.get_ha() == "center":  # an x tick: the nearest panel above it
            frame = min(
                (f for f in frames if f[2] >= box.y1 - 1), key=lambda f: f[2] - box.y1 + abs(0.5 * (f[0] + f[1]) - centre_x)
            )
            expected = frame[0] + (value - edges[0]) / (edges[1] - edges[0]) * (frame[1] - frame[0])
            assert centre_x == pytest.approx(expected, abs=1.5), (label, centre_x, expected)
        else:  # a y tick: the nearest panel to its right
            frame = min(
                (f for f in frames if f[0] >= box.x1 - 1), key=lambda f: f[0] - box.x1 + abs(0.5 * (f[2] + f[3]) - centre_y)
            )
            expected = frame[2] + (value - edges[2]) / (edges[3] - edges[2]) * (frame[3] - frame[2])
            assert centre_y == pytest.approx(expected, abs=1.5), (label, centre_y, expected)
        checked += 1
    assert checked >= 4


def test_paths_with_the_same_ends_are_named_once_on_the_first_panel(drawn):
    meta, analysis, peaks = _case((0.0, 1.0), (0.0, 1.0), 3)
    ends = [[0.1, 0.2], [0.9, 0.8]]
    heat_maps.workspace_heatmaps(meta, analysis, peaks, "t", [("p", ends), ("p-limits", ends), ("q", [[0.5, 0.1], [0.5, 0.9]])])
    axis = drawn[0].axes[0]
    names = [text.get_text() for text in axis.texts if text.get_text() in ("p\np-limits", "q")]
    assert sorted(names) == ["p\np-limits", "q"]
    white = [line for line in axis.get_lines() if line.get_color() == "white"]
    assert len(white) == 2 * 3  # two distinct paths on each of three panels
