"""Figures of the spatial cases: the path in space with the mechanism drawn at five points, and the contact forces.

Both only read the run's files: the sketches from the case's metadata, the normal forces and friction margins from
the per-point files (``normal_force_<k>``, ``friction_margin_<k>``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from report.figures import OKABE_ITO, series_style, to_data_uri


def sketched_in_space(meta: Mapping[str, Any]) -> bool:
    """Whether the case's sketches are 3-D polylines (a spatial mechanism with x, y, z coordinates)."""
    lines = [np.asarray(line) for sketch in meta.get("sketches", []) for line in sketch["lines"]]
    return (
        bool(lines) and all(line.ndim == 2 and line.shape[1] == 3 for line in lines) and {"x", "y", "z"} <= set(meta["coordinates"])
    )


def path_in_space(meta: Mapping[str, Any], analysis: pd.DataFrame) -> str:
    """The object's path in 3-D, with each chain and the contacts' polygon drawn at five points along it."""
    figure = plt.figure(figsize=(5.6, 4.8))
    axis = figure.add_subplot(projection="3d")
    axis.plot(analysis["x"], analysis["y"], analysis["z"], color="crimson", linewidth=2.2, label="path of the reference point")
    sketches = meta.get("sketches", [])
    for index, sketch in enumerate(sketches):
        alpha = 0.3 + 0.7 * (index + 1) / max(len(sketches), 1)
        for line_index, line in enumerate(sketch["lines"]):
            points = np.asarray(line)
            if points.shape[1] != 3:
                continue
            last = line_index == len(sketch["lines"]) - 1
            colour = "0.35" if last else OKABE_ITO[(line_index + 1) % len(OKABE_ITO)]
            axis.plot(*points.T, "--" if last else "-o", color=colour, markersize=2.5, linewidth=1.2, alpha=alpha)
    everything = [np.asarray(line) for sketch in sketches for line in sketch["lines"]] + [analysis[["x", "y", "z"]].to_numpy()]
    stacked = np.vstack([block for block in everything if block.ndim == 2 and block.shape[1] == 3 and len(block)])
    low, high = np.nanmin(stacked, axis=0), np.nanmax(stacked, axis=0)
    middle, half = (low + high) / 2, (high - low).max() / 2
    for setter, centre in zip((axis.set_xlim, axis.set_ylim, axis.set_zlim), middle):
        setter(centre - half, centre + half)
    axis.set_xlabel("x (m)")
    axis.set_ylabel("y (m)")
    axis.set_zlabel("z (m)")
    axis.set_title(f"{meta['name']}: path; chains and contact polygon (dashed) at s = 0, ¼, ½, ¾, 1", fontsize=8)
    axis.legend(fontsize=7, loc="upper left")
    figure.tight_layout()
    return to_data_uri(figure)


def contact_count(frames: Mapping[str, pd.DataFrame]) -> int:
    """How many point contacts the per-point files describe (0 for a case without friction cones)."""
    counts = [sum(column.startswith("normal_force_") for column in frame.columns) for frame in frames.values()]
    return max(counts, default=0)


def contact_forces_along_path(meta: Mapping[str, Any], frames: Mapping[str, pd.DataFrame]) -> str:
    """Per contact: the normal force and the friction margin μ f_n − ‖f_t‖ along s, one series per distributor."""
    contacts = contact_count(frames)
    figure, axes = plt.subplots(2, contacts, figsize=(2.9 * contacts + 0.8, 5.0), sharex=True, squeeze=False)
    for series, (name, frame) in enumerate(frames.items()):
        style = series_style(series)
        for contact in range(contacts):
            for row, kind in enumerate(("normal_force", "friction_margin")):
                column = f"{kind}_{contact + 1}"
                if column in frame:
                    axes[row, contact].plot(
                        frame["s"], frame[column], linewidth=1.1, label=name if contact == 0 and row == 0 else None, **style
                    )
    names = list(meta.get("contact_names") or [])
    for contact in range(contacts):
        title = names[contact] if len(names) == contacts else f"contact {contact + 1}"  # the chain that makes it
        axes[0, contact].set_title(title, fontsize=8, y=1.0)
        axes[1, contact].axhline(0.0, color="crimson", linewidth=0.8, linestyle=":")
        axes[1, contact].set_xlabel("s")
        for row in range(2):
            axes[row, contact].grid(alpha=0.3)
    axes[0, 0].set_ylabel("normal force n·f (N)")
    axes[1, 0].set_ylabel("friction margin μ f_n − ‖f_t‖ (N)\nbelow 0: it slips")
    figure.legend(fontsize=7, loc="lower center", ncol=min(len(frames), 5))
    figure.suptitle(f"{meta['name']}: contact forces, load {meta['load_labels'][0]}", fontsize=9)
    figure.tight_layout(rect=(0, 0.08 + 0.03 * (len(frames) // 5), 1, 1))
    return to_data_uri(figure)
