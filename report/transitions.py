"""The report's view of a path whose contacts are made and broken: the schedule strip, torques and normal forces with
the transition windows shaded, and a table of the transition metrics per method and remedy.

Everything here reads the run's files only: the schedule from the case's metadata (``schedule``), which chain is in
contact and its activation from the analysis file (``contact_<i>``, ``activation_<i>``, ``in_transition``), the
torques and normal forces from the per-point files, the metrics from ``summary.csv``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from report.figures import series_style, to_data_uri
from report.tables import Table, case_table
from run_format import Schema
from run_format.columns import TRANSITION_COLUMNS

TRANSITION_TABLE = ("OK", "max_relative_residual", "within_limits_all", "peak_torque", "max_jump", *TRANSITION_COLUMNS)
"""The columns of the transition table, in order: which rows may rank (coverage, balance, limits) and then the
transition metrics of ``summary.csv``."""

INSTANT = "socp"
"""The instant switch the remedies are measured against: the exact-cone problem they all refine, without a ramp."""

BASELINES = ("qp", "min-norm", "smooth-qp", "analytic-centre")
"""Drawn in the transition figure of a case on which no remedy ran (a welded grasp), where they ran: the bounded and
least-squares baselines, and the path-smoothing and analytic-centre answers."""

MOST_SERIES = 8


def has_schedule(meta: Mapping[str, Any], analysis: pd.DataFrame) -> bool:
    """Whether the case's contacts follow a schedule (its metadata says so and the analysis file carries it)."""
    return bool(meta.get("schedule")) and "in_transition" in analysis


def transition_series(ran: Sequence[str], remedies: Sequence[str]) -> list[str]:
    """The methods the transition figure draws, of those that ran: the instant switch and the remedies (methods whose
    capabilities say they act on contact transitions) where any remedy ran, else the :data:`BASELINES`; at most
    :data:`MOST_SERIES`."""
    ramps = [name for name in ran if name in remedies]
    chosen = [name for name in (INSTANT, *ramps) if name in ran] if ramps else [name for name in BASELINES if name in ran]
    return chosen[:MOST_SERIES]


def transition_table(rows: pd.DataFrame, schema: Schema) -> Table:
    """Per method (combined over loads, as in the case table): coverage, balance, limits and the transition metrics,
    the best value of each marked among the rows that answer as many instances as the most complete one, balance the
    load and keep the limits and cones. Every column is shown."""
    kept = Schema(tuple(replace(schema[name], key=True) for name in TRANSITION_TABLE if name in schema))
    table = case_table(rows, kept)
    table.caption = "Transition metrics: τ and normal-force steps in the windows and away from them, and what holds there"
    return table


def windows(analysis: pd.DataFrame) -> list[tuple[float, float]]:
    """The spans of s marked ``in_transition``, each widened by half a step on either side (so that the step across
    an instant switch is drawn)."""
    s = analysis["s"].to_numpy(dtype=float)
    marked = analysis["in_transition"].to_numpy(dtype=float) > 0
    if s.size < 2 or not marked.any():
        return []
    half = 0.5 * float(np.median(np.diff(s)))
    edges = np.diff(np.concatenate([[0], marked.astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(s[a] - half, s[b] + half) for a, b in zip(starts, ends)]


def _shade(axis: plt.Axes, spans: Sequence[tuple[float, float]]) -> None:
    for low, high in spans:
        axis.axvspan(low, high, color="0.85", linewidth=0, zorder=0)


def _chain_names(meta: Mapping[str, Any], chains: int) -> list[str]:
    names = list(meta["schedule"].get("chains") or [])
    return names if len(names) == chains else [f"chain {index + 1}" for index in range(chains)]


def _strip(axis: plt.Axes, meta: Mapping[str, Any], analysis: pd.DataFrame) -> None:
    """Which chain is in contact when: a bar per chain, dark where its contact carries load, graded by its activation
    across a window, blank where it is lifted."""
    activation = [column for column in analysis.columns if column.startswith("activation_")]
    s = analysis["s"].to_numpy(dtype=float)
    values = analysis[activation].to_numpy(dtype=float).T
    half = 0.5 * float(np.median(np.diff(s))) if s.size > 1 else 0.5
    axis.imshow(
        values,
        aspect="auto",
        cmap="Greys",
        vmin=0.0,
        vmax=1.25,
        interpolation="nearest",
        extent=(s[0] - half, s[-1] + half, len(activation) - 0.5, -0.5),
    )
    axis.set_yticks(range(len(activation)), _chain_names(meta, len(activation)), fontsize=7)
    axis.set_title("contact schedule: dark in contact, graded across a window, blank lifted", fontsize=8)


def transitions_along_path(meta: Mapping[str, Any], analysis: pd.DataFrame, frames: Mapping[str, pd.DataFrame]) -> str:
    """The contact schedule as a strip, then ‖τ‖∞ and each contact's normal force along s, one series per method,
    with the transition windows shaded (load 0)."""
    contacts = max((sum(column.startswith("normal_force_") for column in frame.columns) for frame in frames.values()), default=0)
    heights = [0.22 * max(len(meta["schedule"]["lifted"]), 1) + 0.35, 1.6] + [1.1] * contacts
    figure, axes = plt.subplots(
        len(heights), 1, figsize=(7.2, sum(heights) + 1.1), sharex=True, gridspec_kw={"height_ratios": heights}, squeeze=False
    )
    axes = axes[:, 0]
    spans = windows(analysis)
    _strip(axes[0], meta, analysis)
    names = list(meta.get("contact_names") or [])
    for series, (name, frame) in enumerate(frames.items()):
        style = series_style(series)
        tau = frame[[column for column in frame.columns if column.startswith("tau_")]].to_numpy(dtype=float)
        with np.errstate(invalid="ignore"):
            peak = np.abs(tau).max(axis=1, initial=0.0)
        peak[~np.isfinite(tau).all(axis=1)] = np.nan
        axes[1].plot(frame["s"], peak, linewidth=1.1, label=name, **style)
        for contact in range(contacts):
            column = f"normal_force_{contact + 1}"
            if column in frame:
                axes[2 + contact].plot(frame["s"], frame[column], linewidth=1.1, **style)
    axes[1].set_ylabel("‖τ‖∞ (N·m)", fontsize=8)
    for contact in range(contacts):
        label = names[contact].split(" (")[0] if len(names) == contacts else f"contact {contact + 1}"  # 'FL (point contact)': FL
        axes[2 + contact].set_ylabel(f"f_n {label} (N)", fontsize=8)
    for axis in axes[1:]:
        _shade(axis, spans)
        axis.grid(alpha=0.3)
        axis.tick_params(labelsize=7)
    axes[-1].set_xlabel("s (shaded: transition windows)")
    figure.legend(*axes[1].get_legend_handles_labels(), fontsize=7, loc="lower center", ncol=min(len(frames), 4))
    figure.suptitle(f"{meta['name']}: contacts made and broken, load {meta['load_labels'][0]}", fontsize=9)
    figure.tight_layout(rect=(0, 0.05 + 0.025 * ((len(frames) - 1) // 4), 1, 1))
    return to_data_uri(figure)
