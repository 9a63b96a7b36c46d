"""Every series of a figure can be told apart: no two share both colour and line style, and torques are labelled τ."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from report import crossings as crossing_marks
from report import figures


def styles(axis):
    return [(line.get_color(), line.get_linestyle()) for line in axis.get_lines() if not line.get_label().startswith("_")]


def test_eighteen_distributors_against_distance_are_told_apart(drawn):
    rng = np.random.default_rng(1)
    frames = {
        f"method-{index}": pd.DataFrame(
            {
                "static_distance": rng.uniform(1e-3, 1, 200),
                "kinematic_distance": rng.uniform(1e-3, 1, 200),
                "peak": rng.uniform(0.1, 10, 200),
                "status": "OK",
            }
        )
        for index in range(18)
    }
    figures.torque_versus_distance(frames, "test")
    for axis in drawn[0].axes:
        seen = styles(axis)
        assert len(seen) == 18 and len(set(seen)) == 18


def test_series_styles_are_distinct_up_to_32():
    combos = [tuple(figures.series_style(index).values()) for index in range(32)]
    assert len(set(combos)) == 32


def test_torque_legends_say_tau(drawn):
    meta = {"name": "p", "actuators": ["θ1", "θ2", "θ3"], "lower": None, "upper": None, "crossings": []}
    frame = pd.DataFrame({"s": np.linspace(0, 1, 20), "tau_1": 1.0, "tau_2": 2.0, "tau_3": 3.0, "status": "OK"})
    figures.torques_along_path(meta, {"mu": frame})
    labels = [line.get_label() for line in drawn[0].axes[0].get_lines()]
    assert labels[:3] == ["τ₁", "τ₂", "τ₃"]
    assert drawn[0].axes[0].get_ylabel() == "τᵢ"


def test_crossing_letters_close_together_go_on_alternate_rows():
    rows = crossing_marks.crossing_label_rows([0.10, 0.11, 0.12, 0.30, 0.31])
    assert rows == [0, 1, 2, 0, 1]
    positions = [0.10, 0.11, 0.12, 0.30, 0.31]
    for row in set(rows):  # within a row, letters are at least the gap apart: none overprint
        placed = [p for p, r in zip(positions, rows) if r == row]
        assert all(b - a >= crossing_marks.CROSSING_LABEL_GAP for a, b in zip(placed, placed[1:]))


@pytest.mark.parametrize("count", [3, crossing_marks.MAX_LABELLED_CROSSINGS + 1, 690])
def test_crossings_are_one_collection_that_leaves_the_limits_alone(drawn, count):
    s = np.linspace(0.05, 0.95, count)
    meta = {"name": "p", "lower": None, "upper": None, "crossings": [{"s": float(x), "case": f"S{i}"} for i, x in enumerate(s)]}
    frame = pd.DataFrame({"s": np.linspace(0, 1, 20), "tau_1": np.linspace(-1, 1, 20), "status": "OK"})
    figures.torques_along_path(meta, {name: frame for name in ("mu", "mu2", "r", "qp", "min-max")})  # 3 columns, 2 rows
    axes = drawn[0].axes
    many = count > crossing_marks.MAX_LABELLED_CROSSINGS
    for index, axis in enumerate(axes[:5]):
        (lines,) = axis.collections
        segments = lines.get_segments()
        assert [segment[0][0] for segment in segments] == pytest.approx(list(s))
        assert {segment[1][1] for segment in segments} == ({0.05} if many else {1.0})  # a rug, or full height
        assert axis.get_ylim()[0] > -1.5 and axis.get_ylim()[1] < 1.5  # the marks (axes fraction) do not stretch y
        letters = [text.get_text() for text in axis.texts]
        assert letters == ([] if many or index >= 3 else [f"S{i}" for i in range(count)])  # letters on the top row only
    assert ("ticked on the s axis" in drawn[0]._suptitle.get_text()) == many


def _apart_and_inside(figure):
    """Draw ``figure``; assert that no panel's decorations reach into another's or out of the figure; return them."""
    figure.canvas.draw()
    boxes = _decoration_boxes(figure)
    width, height = figure.canvas.get_width_height()
    for box in boxes:
        assert box.x0 >= 0 and box.y0 >= 0 and box.x1 <= width and box.y1 <= height, box
    for first in range(len(boxes)):
        for second in range(first + 1, len(boxes)):
            a, b = boxes[first], boxes[second]
            assert min(a.x1, b.x1) - max(a.x0, b.x0) <= 0 or min(a.y1, b.y1) - max(a.y0, b.y0) <= 0, (first, second, a, b)
    return boxes


def _decoration_boxes(figure):
    """Each visible panel's box with its tick labels, axis labels and title (the room tight_layout would measure)."""
    renderer = figure.canvas.get_renderer()
    return [axis.get_tightbbox(renderer) for axis in figure.axes if axis.get_visible()]


@pytest.mark.parametrize("scale", [1e-7, 1.0, 123456.0, -9.87e8])
def test_path_panels_with_fixed_margins_keep_their_labels_apart_and_inside(drawn, scale):
    """No tick label, axis label or title of a panel reaches into another panel's, nor out of the figure, for values of
    any size: fixed margins replaced tight_layout, and the tick labels' width is bounded (an offset takes the rest)."""
    s = np.linspace(0, 1, 50)
    meta = {"name": "p", "lower": [-2.5 * abs(scale)] * 3, "upper": [2.5 * abs(scale)] * 3, "crossings": [{"s": 0.5, "case": "A"}]}
    frame = pd.DataFrame({"s": s, "status": "OK", **{f"tau_{i}": scale * (np.sin(7 * s + i) + 0.001 * i) for i in (1, 2, 3)}})
    figures.torques_along_path(meta, {f"method-{index}": frame for index in range(10)})  # 4 columns, 3 rows
    figure = drawn[0]
    _apart_and_inside(figure)
    labels = [label.get_text() for axis in figure.axes for label in axis.get_yticklabels()]
    assert max(len(label) for label in labels) <= 7, labels


@pytest.mark.parametrize(("scale", "sets", "tall"), [(1e-6, 6, True), (1.0, 3, False), (2.5e5, 10, True), (-7.5e8, 4, False)])
def test_force_ellipse_panels_with_fixed_margins_keep_their_labels_apart_and_inside(drawn, scale, sets, tall):
    """The force-ellipse panels, placed by fixed margins instead of tight_layout: no tick label, axis label or title
    of a panel reaches into another's or out of the figure, for coordinates of any size, 1–4 rows, and paths that
    fill the panels' width or their height (equal aspect)."""
    s = np.linspace(0, 1, 40)
    analysis = pd.DataFrame({"x": scale * (0.3 + (0.3 if tall else 1.0) * s), "y": scale * (1.7 - (2.0 if tall else 0.5) * s)})
    labels = [f"{i},{i + 1}" for i in range(sets)]
    ellipses = {label: [(abs(scale) * 0.05 * (1 + k % 3), abs(scale) * 0.01, 10.0 * k) for k in range(5)] for label in labels}
    meta = {
        "name": "p",
        "coordinates": ["x", "y"],
        "singularity_names": {labels[0]: "A"},
        "ellipsoids": {"sets": ellipses, "points": [0, 10, 20, 30, 39]},
    }
    figures.force_ellipsoids_along_path(meta, analysis)
    figure = drawn[0]
    boxes = _apart_and_inside(figure)
    assert len(boxes) == sets
    height = figure.canvas.get_width_height()[1]
    suptitle = figure._suptitle.get_window_extent(figure.canvas.get_renderer())
    assert suptitle.y1 <= height and all(suptitle.y0 >= box.y1 - 1 for box in boxes)


def test_panels_are_scaled_to_the_data_with_near_limits_drawn_and_far_ones_named():
    import matplotlib.pyplot as plt

    figure, (small, large) = plt.subplots(1, 2)
    data = np.array([[-4.0, 1.0], [5.0, 2.0]])
    note = figures.scale_to_data(small, data, [-35.0, 35.0])
    low, high = small.get_ylim()
    assert -4.7 < low < -4.0 and 5.0 < high < 5.7  # 5 % of the 9 N·m span: 5 N·m curves are not flat
    assert note == "limits -35, 35 off the scale" and not [line for line in small.get_lines()]
    assert figures.scale_to_data(large, 6 * data, [-35.0, 35.0]) == ""  # within 1.5 spans: drawn, and in view
    low, high = large.get_ylim()
    assert low < -35.0 and high > 35.0 and len(large.get_lines()) == 2
    plt.close(figure)


def test_urdf_torques_are_labelled_by_chain_and_joint():
    actuators = ["FL.HAA", "FL.HFE", "FR.HAA", "FR.HFE"]
    assert [figures.torque_label(k, actuators) for k in range(4)] == ["τ₁ FL j1", "τ₂ FL j2", "τ₃ FR j1", "τ₄ FR j2"]
    assert figures.torque_label(2, ["θ1", "θ2", "θ3"]) == "τ₃"
