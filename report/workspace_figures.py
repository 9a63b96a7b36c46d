"""The workspace of a bounded case: wrench feasibility, capacity margin and wrench closure maps, and who serves it.

Drawn from the columns :mod:`benchmarks.analysis.workspace` writes to a case's
analysis file; the fractions come from the distributors' per-point files.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from report.figures import literal, plt, to_data_uri

WORKSPACE_COLUMNS = ("capacity_margin", "wrench_feasible_loads", "wrench_closure")
FRICTION_COLUMN = "friction_feasible_loads"
"""On a case with friction cones: the loads the bounds and the exact cones together can balance (an SOCP test)."""


def feasible_loads(analysis: pd.DataFrame) -> tuple[np.ndarray, str]:
    """Per point, the loads that can be balanced, and by what test: with the friction cones where the case has them
    (the zonotope alone knows only the bounds, and would call loads feasible that the cones forbid)."""
    if FRICTION_COLUMN in analysis:
        return analysis[FRICTION_COLUMN].to_numpy(dtype=float), "an SOCP test with the limits and the exact friction cones"
    return analysis["wrench_feasible_loads"].to_numpy(dtype=float), "the zonotope test"


def has_workspace(analysis: pd.DataFrame) -> bool:
    """Whether the analysis file carries the workspace columns (bounded cases only)."""
    return all(column in analysis for column in WORKSPACE_COLUMNS)


def workspace_maps(meta: Mapping[str, Any], analysis: pd.DataFrame) -> str:
    """Three maps over the grid: loads balanced within the bounds, the capacity margin, and wrench closure."""
    x_axis, y_axis = (np.asarray(axis) for axis in meta["grid_axes"])
    shape = (y_axis.size, x_axis.size)
    loads = len(meta["loads"])
    figure, axes = plt.subplots(1, 3, figsize=(11.5, 3.4), sharex=True, sharey=True)
    values, _ = feasible_loads(analysis)
    feasible = values.reshape(shape)
    mesh = axes[0].pcolormesh(x_axis, y_axis, feasible, cmap="viridis", vmin=0, vmax=loads, shading="auto")
    figure.colorbar(mesh, ax=axes[0], shrink=0.8, label=f"loads balanced (of {loads})")
    with_cones = FRICTION_COLUMN in analysis
    axes[0].set_title("feasibility with the friction cones" if with_cones else "wrench feasibility", fontsize=9, y=1.0)
    margin = analysis["capacity_margin"].to_numpy(dtype=float).reshape(shape)
    reach = float(np.nanmax(np.abs(margin))) if np.isfinite(margin).any() else 1.0
    mesh = axes[1].pcolormesh(x_axis, y_axis, margin, cmap="RdBu", vmin=-reach, vmax=reach, shading="auto")
    if np.isfinite(margin).any() and np.nanmin(margin) < 0 < np.nanmax(margin):
        axes[1].contour(x_axis, y_axis, margin, levels=[0.0], colors="black", linewidths=1.0)
    figure.colorbar(mesh, ax=axes[1], shrink=0.8, label="capacity margin (worst load)")
    axes[1].set_title("capacity margin: distance to the zonotope's boundary", fontsize=9, y=1.0)
    closure = analysis["wrench_closure"].astype(bool).to_numpy().reshape(shape).astype(float)
    axes[2].pcolormesh(x_axis, y_axis, closure, cmap="Greys", vmin=0, vmax=1.5, shading="auto")
    axes[2].set_title(f"wrench closure: {closure.mean():.0%} of the grid (grey)", fontsize=9, y=1.0)
    for axis in axes:
        axis.set_aspect("equal")
        first, second = meta.get("grid_coordinates") or meta["coordinates"][:2]  # the grid's two coordinates
        axis.set_xlabel(first, fontsize=8)
        axis.set_ylabel(second, fontsize=8)
    figure.suptitle(literal(f"{meta['name']}: where the loads can be balanced within the tension bounds"), fontsize=10)
    return to_data_uri(figure)


def served_fractions(analysis: pd.DataFrame, peaks: Mapping[str, np.ndarray], loads: int, leaving: Sequence[str] = ()) -> str:
    """The share of the grid where all ``loads`` are feasible, and the share each method serves (all loads OK, in bounds).

    ``leaving`` names the methods that leave the bounds somewhere: no share
    counts for them, since their answers break the problem's constraints.
    """
    values, test = feasible_loads(analysis)
    everywhere = float(np.mean(values == loads))
    served = {name: float(np.mean(np.isfinite(values).all(axis=0))) for name, values in peaks.items()}
    listed = ", ".join(f"{name} {share:.0%}" for name, share in sorted(served.items(), key=lambda item: -item[1]))
    text = (
        f"Every load can be balanced within the bounds at {everywhere:.0%} of the grid ({test}, independent of "
        f"the methods ranked). Share of the grid where a method answers every load within the bounds: {listed or 'none ran'}."
    )
    if leaving:
        verb = "leaves" if len(leaving) == 1 else "leave"
        text += f" {', '.join(leaving)} {verb} the bounds: no share counts for {'it' if len(leaving) == 1 else 'them'}."
    return text
