"""Figures of the report, drawn with matplotlib from a run's tables and embedded as PNG data URIs.

Every function takes what it draws (data frames and the case metadata read
from ``cases/<case>.json``) and returns a ``data:image/png;base64,…`` string,
so the page needs no network and no other file.
"""

from __future__ import annotations

import base64
import io
from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402

from report.crossings import crossings_note, mark_crossings  # noqa: E402
from report.panel_layout import (  # noqa: E402
    bounded_tick_labels,
    grid_margins,
    letter_rise,
    plain_log_labels,  # noqa: E402
)

DPI = 90
CLIP_PERCENTILE = 98.0
CLIP_FACTOR = 1.5
"""Curves that blow up at a singularity are clipped at 1.5 times the 98th percentile of their magnitude,
so that a blow-up at a few points does not flatten the rest of the curve."""

OKABE_ITO = ("#000000", "#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7")
"""The Okabe–Ito palette: eight colours told apart with every common colour-vision deficiency."""

LINE_STYLES = ("-", "--", ":", "-.")

LEGEND_ROWS = 16
"""The most names a legend beside a 3.8-inch-high figure lists in one column (at 7 points)."""


def series_style(index: int) -> dict[str, Any]:
    """Colour and line style of series ``index`` of a figure: 8 colours × 4 styles, so 32 series never share both."""
    return {"color": OKABE_ITO[index % len(OKABE_ITO)], "linestyle": LINE_STYLES[(index // len(OKABE_ITO)) % len(LINE_STYLES)]}


def torque_label(actuator: int, actuators: Sequence[str] = ()) -> str:
    """τ₁, τ₂, …: the legend of a torque series (the actuator's own label is a joint angle, θ), with the chain and the
    joint's number in it where the actuators are labelled 'chain.joint' (a URDF robot): 'τ₄ finger1 j1'."""
    name = "τ" + str(actuator + 1).translate(str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉"))
    labels = list(actuators)
    if actuator < len(labels) and all("." in label for label in labels):
        chains = [label.split(".", 1)[0] for label in labels]
        return f"{name} {chains[actuator]} j{chains[: actuator + 1].count(chains[actuator])}"
    return name


def scale_to_data(axis: Axes, values: np.ndarray, bounds: Sequence[float]) -> str:
    """The panel's y range from the data (5 % margin), the limits drawn as dashed lines where they fall within it or
    near it (up to 1.5× its span away); returns a note naming the limits left off the scale ('' for none), so that
    5 N·m curves under ±35 N·m limits are not drawn flat."""
    finite = values[np.isfinite(values)]
    low, high = (float(finite.min()), float(finite.max())) if finite.size else (-1.0, 1.0)
    span = max(high - low, 1e-12 * max(abs(low), abs(high), 1.0))
    near = [b for b in bounds if low - 1.5 * span <= b <= high + 1.5 * span]
    far = [b for b in bounds if b not in near]
    low, high = min([low, *near]), max([high, *near])
    margin = 0.05 * max(high - low, span)
    axis.set_ylim(low - margin, high + margin)
    for bound in near:
        axis.axhline(bound, color="k", linewidth=0.6, linestyle="--")
    return f"limits {', '.join(f'{b:.3g}' for b in far)} off the scale" if far else ""


def to_data_uri(figure: plt.Figure) -> str:
    """Render ``figure`` as a PNG data URI and close it."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI)
    plt.close(figure)
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


def warm_up() -> None:
    """Draw and encode a small figure with text, so that font lookup and caches are set up in this process."""
    figure, axis = plt.subplots(figsize=(2, 1))
    axis.plot([0, 1], [0, 1], label="τ")
    axis.set_title("μ_S, r_S")
    axis.legend()
    to_data_uri(figure)


def _clip_limit(values: np.ndarray) -> float:
    finite = np.abs(values[np.isfinite(values)])
    if not finite.size:
        return 1.0
    return max(CLIP_FACTOR * float(np.percentile(finite, CLIP_PERCENTILE)), 1e-12)


def _clipped(values: np.ndarray, limit: float) -> bool:
    return bool(np.any(np.abs(values[np.isfinite(values)]) > limit))


def path_on_workspace(meta: Mapping[str, Any], analysis: pd.DataFrame) -> str:
    """The path drawn in the plane, with the mechanism sketched at a few points (Figs. 3(a), 4(a))."""
    figure, axis = plt.subplots(figsize=(5.2, 4.4))
    x, y = meta["coordinates"][:2]
    axis.plot(analysis[x], analysis[y], color="crimson", linewidth=2.2, label="path", zorder=3)
    for index, sketch in enumerate(meta.get("sketches", [])):
        for line_index, line in enumerate(sketch["lines"]):
            points = np.asarray(line)
            axis.plot(
                points[:, 0],
                points[:, 1],
                "-o",
                color=OKABE_ITO[line_index % len(OKABE_ITO)],
                markersize=3.5,
                linewidth=1.4,
                alpha=0.35 + 0.65 * (index + 1) / max(len(meta["sketches"]), 1),
            )
    crossings = meta.get("crossings", [])
    for crossing in crossings:
        position = crossing["position"]
        low = int(np.floor(position))
        high = min(low + 1, len(analysis) - 1)
        fraction = position - low
        px = (1 - fraction) * analysis[x].iloc[low] + fraction * analysis[x].iloc[high]
        py = (1 - fraction) * analysis[y].iloc[low] + fraction * analysis[y].iloc[high]
        axis.plot(px, py, "k*", markersize=9, zorder=4)
        axis.annotate(crossing["case"], (px, py), textcoords="offset points", xytext=(6, 4), fontsize=9)
    axis.set_aspect("equal")
    axis.set_xlabel(x)
    axis.set_ylabel(y)
    axis.set_title(f"{meta['name']}: path, mechanism at s = 0, ¼, ½, ¾, 1", fontsize=9, y=1.0)
    axis.grid(alpha=0.3)
    figure.tight_layout()
    return to_data_uri(figure)


def basic_solutions_along_path(meta: Mapping[str, Any], analysis: pd.DataFrame) -> str:
    """u_ij,1 and u_ij,2 (the torques of actuators i and j) for every primary set along s (Figs. 3(b)–(c), 4(b))."""
    sets = meta["primary_sets"]
    columns = min(3, len(sets))
    rows = int(np.ceil(len(sets) / columns))
    figure, axes = plt.subplots(rows, columns, figsize=(3.3 * columns, 2.4 * rows), sharex=True, squeeze=False)
    s = analysis["s"].to_numpy()
    for index, label in enumerate(sets):
        axis = axes.flat[index]
        bounded_tick_labels(axis)
        members = [column for column in analysis.columns if column.startswith(f"u_{label}_tau")]
        values = analysis[members].to_numpy()
        limit = _clip_limit(values)
        for member_index, column in enumerate(members):
            axis.plot(
                s,
                np.clip(values[:, member_index], -limit, limit),
                linewidth=1.2,
                label=f"u{label.replace('-', '')},{member_index + 1} = τ{column.rsplit('tau', 1)[1]}",
            )
        mark_crossings(axis, meta, labels=index < columns)
        name = meta["singularity_names"].get(label, "")
        note = f", clipped at ±{limit:.3g}" if _clipped(values, limit) else ""
        axis.set_title(f"set {label}" + (f" (case {name})" if name and name != label else "") + note, fontsize=9, pad=12, y=1.0)
        axis.legend(fontsize=7, loc="best")
        axis.grid(alpha=0.3)
    for axis in axes.flat[len(sets) :]:
        axis.set_visible(False)
    for axis in axes[-1]:
        axis.set_xlabel("s")
    figure.suptitle(f"{meta['name']}: basic solutions u_S of eq. (9)", fontsize=10)
    grid_margins(figure, rows, columns, left=0.7, top=0.7 + letter_rise(meta, 1.9))
    return to_data_uri(figure)


def indices_along_path(meta: Mapping[str, Any], analysis: pd.DataFrame, thresholds: Sequence[float] = ()) -> str:
    """r_ij and μ_ij of every primary set along s (Figs. 3(d), 4(c)), with the claims' thresholds on r drawn."""
    figure, (left, right) = plt.subplots(1, 2, figsize=(10, 3.4), sharex=True)
    s = analysis["s"].to_numpy()
    mu_values = analysis[[f"mu_{label}" for label in meta["primary_sets"]]].to_numpy()
    limit = _clip_limit(mu_values)
    for index, label in enumerate(meta["primary_sets"]):
        style = series_style(index + 1)  # black is the switching curve's
        left.plot(s, analysis[f"rcond_{label}"], linewidth=1.2, label=label, **style)
        right.plot(s, np.clip(analysis[f"mu_{label}"], 0, limit), linewidth=1.2, label=label, **style)
    left.plot(
        s, analysis[[f"rcond_{label}" for label in meta["primary_sets"]]].max(axis=1), "k--", linewidth=1, label="best (switching)"
    )
    for threshold in thresholds:
        left.axhline(threshold, color="0.45", linewidth=0.9, linestyle=(0, (1, 3)), label=f"claim: best r ≥ {threshold:g}")
    left.set_ylabel("r_S")
    right.set_ylabel("μ_S")
    mu_title = "μ_S = |det Γ_S| (eq. 10)" + (f", clipped at {limit:.3g}" if _clipped(mu_values, limit) else "")
    for axis, title in ((left, "r_S = 1/cond Γ_S (eq. 10)"), (right, mu_title)):
        bounded_tick_labels(axis)
        mark_crossings(axis, meta)
        axis.set_title(title, fontsize=9, pad=12, y=1.0)
        axis.set_xlabel("s")
        axis.grid(alpha=0.3)
    left.set_ylim(0, 1.02)
    left.legend(fontsize=7, ncol=2)
    figure.suptitle(meta["name"], fontsize=10)
    grid_margins(figure, 1, 2, top=0.7 + letter_rise(meta, 2.2), wspace=0.95)
    return to_data_uri(figure)


def force_ellipsoids_along_path(meta: Mapping[str, Any], analysis: pd.DataFrame) -> str:
    """Each primary set's force ellipse of eq. (11) at points along the path, drawn in wrench space at each point.

    The ellipse of set S holds the wrenches its actuators supply with ‖u_S‖ ≤ 1: it flattens at a static
    singularity of S (σ₂ → 0) and grows at a kinematic one. One scale for every panel, so sizes compare.
    """
    from matplotlib.patches import Ellipse

    data = meta["ellipsoids"]
    labels = list(data["sets"])
    x, y = meta["coordinates"][:2]
    points = analysis[[x, y]].to_numpy()[data["points"]]
    spacing = float(np.median(np.linalg.norm(np.diff(points, axis=0), axis=1))) if len(points) > 1 else 1.0
    largest = np.array([axes[0] for label in labels for axes in data["sets"][label]])
    typical = float(np.percentile(largest, 75)) if largest.size else 1.0
    scale = 0.45 * spacing / max(typical, 1e-300)
    columns = min(3, len(labels))
    rows = int(np.ceil(len(labels) / columns))
    figure, axes = plt.subplots(rows, columns, figsize=(3.4 * columns, 3.0 * rows), squeeze=False, sharex=True, sharey=True)
    clipped = False
    for index, label in enumerate(labels):
        axis = axes.flat[index]
        axis.plot(analysis[x], analysis[y], color="0.6", linewidth=0.8)
        for (cx, cy), (major, minor, angle) in zip(points, data["sets"][label]):
            width, height = 2 * scale * major, 2 * scale * minor
            limit = 3 * spacing
            clipped |= width > limit
            ellipse = Ellipse((cx, cy), min(width, limit), min(height, limit), angle=angle, fill=False, linewidth=1.0)
            ellipse.set_edgecolor(OKABE_ITO[(index + 1) % len(OKABE_ITO)])
            axis.add_patch(ellipse)
        name = meta["singularity_names"].get(label, "")
        axis.set_title(f"set {label}" + (f" (singular at {name})" if name else ""), fontsize=9, y=1.0)
        axis.set_aspect("equal")
        axis.set_xlabel(x, fontsize=8)
        axis.set_ylabel(y, fontsize=8)
        bounded_tick_labels(axis, both=True)
    for axis in axes.flat[len(labels) :]:
        axis.set_visible(False)
    note = ", clipped at 3× the spacing of the points" if clipped else ""
    figure.suptitle(f"{meta['name']}: force ellipses of eq. (11), one scale for all{note}", fontsize=10)
    grid_margins(figure, rows, columns, hspace=0.65)  # each row's x label above the next row's titles
    return to_data_uri(figure)


def torques_along_path(meta: Mapping[str, Any], frames: Mapping[str, pd.DataFrame]) -> str:
    """τ along s for each distributor, one panel each, singularity crossings marked A–F (Figs. 3(e)–(f), 4(d)–(f))."""
    names = list(frames)
    columns = 4 if len(names) > 6 else min(3, max(len(names), 1))
    rows = max(int(np.ceil(len(names) / columns)), 1)
    figure, axes = plt.subplots(rows, columns, figsize=(3.1 * columns, 2.3 * rows), sharex=True, squeeze=False)
    bounds = (meta.get("lower") or []) + (meta.get("upper") or [])
    bound_lines = sorted({float(bound) for bound in bounds if bound is not None and abs(bound) < 1e300})  # one line each
    for index, name in enumerate(names):
        axis = axes.flat[index]
        bounded_tick_labels(axis)
        frame = frames[name]
        torques = _torques(frame)
        limit = _clip_limit(torques)
        actuators = meta.get("actuators") or []
        for actuator in range(torques.shape[1]):
            clipped = np.clip(torques[:, actuator], -limit, limit)
            axis.plot(frame["s"], clipped, linewidth=1.1, label=torque_label(actuator, actuators), **series_style(actuator))
        off_scale = scale_to_data(axis, np.clip(torques, -limit, limit), bound_lines)
        mark_crossings(axis, meta, labels=index < columns)
        letter = (meta.get("subfigures") or {}).get(name)
        paper = f" — {meta.get('figure', '')}({letter})" if letter else ""
        notes = [f"clipped at ±{limit:.3g}"] if _clipped(torques, limit) else []
        notes += [off_scale] if off_scale else []
        axis.set_title(name + paper + (f" ({'; '.join(notes)})" if notes else ""), fontsize=9, pad=12, y=1.0)
        axis.grid(alpha=0.3)
        if index == 0:
            axis.legend(fontsize=7)
    for axis in axes.flat[len(names) :]:
        axis.set_visible(False)
    for axis in axes[-1]:
        axis.set_xlabel("s")
    for axis in axes[:, 0]:
        axis.set_ylabel("τᵢ")
    figure.suptitle(f"{meta['name']}: torques{crossings_note(meta)}", fontsize=10)
    grid_margins(figure, rows, columns, top=0.7 + letter_rise(meta, 1.8))
    return to_data_uri(figure)


def _torques(frame: pd.DataFrame) -> np.ndarray:
    columns = [column for column in frame.columns if column.startswith("tau_")]
    torques = frame[columns].to_numpy(dtype=np.float64, copy=True)
    # OK answers, and the unbalanced τ of a formula kept for comparison (eq. 15 as printed), which the errata figures draw
    torques[~np.isin(frame["status"].to_numpy(), ("OK", "UNBALANCED"))] = np.nan
    return torques


def singular_curves_legend(meta: Mapping[str, Any]) -> list[tuple[str, str, str]]:
    """(colour, set, name) of each set's curve, for the text under a heat map (none where the sets' columns are left out)."""
    result = []
    if not meta.get("per_set_columns", True):
        return result
    for index, label in enumerate(meta["primary_sets"]):
        result.append((OKABE_ITO[index % len(OKABE_ITO)], label, meta["singularity_names"].get(label, label)))
    return result


def torque_versus_distance(frames: Mapping[str, pd.DataFrame], title: str, bins: int = 40) -> str:
    """Peak |τ| against the scale-free distance to the nearest static and kinematic singularity, log–log.

    Each line is the largest peak in logarithmic bins of the distance.
    """
    columns = 1 if len(frames) <= LEGEND_ROWS else 2  # more names than fit the figure's height: two columns
    right = 0.8 if columns == 1 else 0.68
    figure, axes = plt.subplots(1, 2, figsize=(10 if columns == 1 else 12.5, 3.8), sharey=True)
    for panel, (column, label) in enumerate(
        (("static_distance", "static (det Γ_S → 0)"), ("kinematic_distance", "kinematic (det ⁱJ → 0)"))
    ):
        axis = axes[panel]
        drawn = False
        for index, (name, frame) in enumerate(frames.items()):
            distance = frame[column].to_numpy(dtype=np.float64)
            peak = frame["peak"].to_numpy(dtype=np.float64)
            use = np.isfinite(distance) & np.isfinite(peak) & (distance > 0) & (peak > 0) & (frame["status"].to_numpy() == "OK")
            if np.count_nonzero(use) < 2:
                continue
            edges = np.logspace(np.log10(distance[use].min()), np.log10(distance[use].max()), bins + 1)
            which = np.clip(np.digitize(distance[use], edges) - 1, 0, bins - 1)
            maxima = np.full(bins, np.nan)
            np.fmax.at(maxima, which, peak[use])
            centres = np.sqrt(edges[:-1] * edges[1:])
            axis.plot(
                centres,
                maxima,
                marker=".",
                linewidth=1.1,
                label=name,
                **series_style(index),
            )
            drawn = True
        if drawn:
            axis.set_xscale("log")
            axis.set_yscale("log")
            plain_log_labels(axis.xaxis)
            plain_log_labels(axis.yaxis)
        axis.set_xlabel(f"distance to the nearest {label}")
        axis.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("largest peak |τ| in the bin")
    handles, names = axes[0].get_legend_handles_labels()
    if handles:
        figure.legend(handles, names, loc="center left", bbox_to_anchor=(right + 0.01, 0.5), fontsize=7, ncols=columns)
    figure.suptitle(title, fontsize=10)
    # fixed margins rather than tight_layout, which cost 40 % of the figure: its labels are of bounded width
    # (log ticks such as 4×10⁻¹⁵ on both axes, one line of axis label each)
    figure.subplots_adjust(left=0.085, right=right, bottom=0.14, top=0.89, wspace=0.06)
    return to_data_uri(figure)


def literal(text: str) -> str:
    """``text`` shown as written: a ``$`` from a user's file would otherwise start matplotlib's mathtext."""
    return str(text).replace("$", r"\$")


def study_axes(study: pd.DataFrame, axes: list[str], metrics: list[tuple[str, str]]) -> str:
    """One row of panels per study axis: each metric against the axis value, worst over the other axes, per distributor."""
    rows = max(len(axes), 1)
    figure, grid = plt.subplots(rows, len(metrics), figsize=(4.0 * len(metrics), 2.9 * rows), squeeze=False)
    for row, axis_name in enumerate(axes):
        labels = list(dict.fromkeys(study[axis_name].astype(str)))
        positions = {label: index for index, label in enumerate(labels)}
        series = study["distributor"].astype(str)
        if axis_name.startswith("options."):  # an axis over a distributor's option: its specs are one series
            target = axis_name.split(".")[1]
            series = series.where(~series.str.startswith(f"{target}("), target)
        for column, (metric, title) in enumerate(metrics):
            axis = grid[row, column]
            for index, (name, group) in enumerate(study.groupby(series, sort=False)):
                worst = group.groupby(group[axis_name].astype(str))[metric].max()
                x = [positions[label] for label in worst.index]
                order = np.argsort(x)
                style = series_style(index)
                axis.plot(np.array(x)[order], worst.to_numpy()[order], marker="o", label=literal(name), **style)
            ticks = [literal(label if len(label) < 28 else label[:25] + "…") for label in labels]
            axis.set_xticks(range(len(labels)), ticks, fontsize=7, rotation=15)
            axis.set_title(f"{title} against {literal(axis_name)}", fontsize=9, y=1.0)
            axis.grid(alpha=0.3)
    grid[0, 0].legend(fontsize=7)
    figure.tight_layout()
    return to_data_uri(figure)
