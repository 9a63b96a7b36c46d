"""Fig. 2 of the paper: the dual arm in each singular configuration A–F of Table I.

Drawn from the configurations the run found (``singular_configurations`` in a
case's metadata, :mod:`benchmarks.mechanisms.fig2`); this module only reads them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from report.figures import OKABE_ITO, to_data_uri

ARM_JOINTS = ((0, 1, 4), (2, 3, 4))
"""Joints (0-based, of 1–5) along each arm: base, elbow, object point."""


def _aligned_line(joints: np.ndarray, collinear: Sequence[int]) -> np.ndarray:
    """The segment through the aligned joints, extended a little past the outermost two."""
    points = joints[[index - 1 for index in collinear]]
    direction = points[-1] - points[0]
    spread = np.ptp(points, axis=0)
    axis = direction / np.linalg.norm(direction) if np.linalg.norm(direction) > 0 else np.array([1.0, 0.0])
    along = (points - points[0]) @ axis
    margin = 0.15 * max(float(np.ptp(along)), float(np.max(spread)), 1e-9)
    return np.stack([points[0] + (along.min() - margin) * axis, points[0] + (along.max() + margin) * axis])


def singular_configurations_figure(configurations: Sequence[Mapping[str, Any]], title: str) -> str:
    """Six panels, one per case of Table I: both arms, joints 1–5 numbered, and the aligned joints' line dashed."""
    count = len(configurations)
    columns = min(3, count)
    rows = int(np.ceil(count / columns))
    figure, axes = plt.subplots(rows, columns, figsize=(3.3 * columns, 3.2 * rows), squeeze=False)
    for axis, found in zip(axes.flat, configurations):
        joints = np.asarray(found["joints"])
        for arm, members in enumerate(ARM_JOINTS):
            chain = joints[list(members)]
            axis.plot(chain[:, 0], chain[:, 1], "-o", color=OKABE_ITO[5 if arm == 0 else 6], linewidth=2.0, markersize=4)
        line = _aligned_line(joints, found["collinear"])
        axis.plot(line[:, 0], line[:, 1], "--", color="0.35", linewidth=1.0)
        for index, (x, y) in enumerate(joints):
            bold = index + 1 in found["collinear"]
            axis.annotate(
                str(index + 1),
                (x, y),
                textcoords="offset points",
                xytext=(5, 4),
                fontsize=8,
                fontweight="bold" if bold else "normal",
            )
        axis.plot(*joints[[0, 2]].T, "ks", markersize=6)  # the two fixed bases
        axis.set_aspect("equal")
        axis.margins(0.18)
        axis.grid(alpha=0.3)
        axis.set_xlabel("x")
        axis.set_ylabel("y")
        aligned = ", ".join(str(j) for j in found["collinear"])
        axis.set_title(
            f"({found['case']}) set {found['set'].replace('-', ',')}, {found['kind']}: axes {aligned} aligned", fontsize=8, y=1.0
        )
    for axis in list(axes.flat)[count:]:
        axis.set_visible(False)
    figure.suptitle(title, fontsize=9)
    figure.tight_layout()
    return to_data_uri(figure)
