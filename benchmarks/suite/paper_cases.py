"""The built-in cases of the paper's mechanisms and of the planar examples beside them: the dual arm's two paths
(Figs. 3 and 4) with and without limits, its workspace grids, the 3-RRR platform's path and the 4-cable robot."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from benchmarks.mechanisms import CableRobot4, DualArm2R, PlanarPlatform3RRR
from benchmarks.suite.case import Case, grid_points, line_path, load_ring, reachable_box, symmetric_limits, wrench_label

PAPER_WRENCH = (1.0, 2.0)
"""w for the paper's load −i − 2j (Figs. 3 and 4)."""

PAPER_TORQUE_LIMIT = 1.0
"""τ_max of the limits variants of the paper paths, |τᵢ| ≤ τ_max.

Chosen from the per-point min-max peaks of our geometry: on the horizontal
path they range over [0.39, 1.01] and on the vertical one over [0.73, 1.28],
while the min-norm peaks reach 1.07 and 1.38. With τ_max = 1 the limits are
active (min-norm exceeds them, min-max does not) at some points and the
problem is infeasible (min-max exceeds them) at others, on both paths; a test
checks this.
"""


PAPER_SUBFIGURES = {
    "Fig. 3": {"path": "a", "basic solutions": "b, c", "indices": "d", "r": "e", "mu": "f"},
    "Fig. 4": {"path": "a", "basic solutions": "b", "indices": "c", "mu": "d", "mu2": "f"},
}
"""Which panel of the paper's Figs. 3 and 4 each figure of ours redraws (the text calls μ² on path 2 'Fig. 4(f)')."""


def _paper_path(name: str, direction: str, *, count: int, limited: bool) -> Case:
    mechanism = DualArm2R.paper()
    if direction == "horizontal":
        points, s = line_path((-0.5, 0.1), (0.5, 0.1), count)
        figure, follow = "Fig. 3", True
        where = "x from −0.5 to 0.5 at y = 0.1 (Fig. 3); the elbow branches follow through case A at x = 0"
    else:
        points, s = line_path((0.5, -0.5), (0.5, 1.5), count)
        figure, follow = "Fig. 4", False
        where = "x = 0.5, y from −0.5 to 1.5 (Fig. 4), crossing cases C, D and B"
    lower = upper = None
    description = f"dual arm, {where}, w = (1, 2)"
    if limited:
        lower, upper = symmetric_limits(mechanism.n_actuators, PAPER_TORQUE_LIMIT)
        description += f", |τᵢ| ≤ {PAPER_TORQUE_LIMIT:g} (active at some points, infeasible at others)"
        figure = ""
    return Case(
        name=name,
        description=description,
        mechanism=mechanism,
        points=points,
        layout="path",
        loads=np.array([PAPER_WRENCH]),
        load_labels=(wrench_label(PAPER_WRENCH),),
        lower=lower,
        upper=upper,
        parameter=s,
        follow_branch=follow,
        figure=figure,
    )


def paper_horizontal(count: int = 1001) -> Case:
    """The horizontal path of Fig. 3."""
    return _paper_path("paper-horizontal", "horizontal", count=count, limited=False)


def paper_vertical(count: int = 1001) -> Case:
    """The vertical path of Fig. 4."""
    return _paper_path("paper-vertical", "vertical", count=count, limited=False)


def paper_horizontal_limits(count: int = 1001) -> Case:
    """Fig. 3's path with |τᵢ| ≤ PAPER_TORQUE_LIMIT."""
    return _paper_path("paper-horizontal-limits", "horizontal", count=count, limited=True)


def paper_vertical_limits(count: int = 1001) -> Case:
    """Fig. 4's path with |τᵢ| ≤ PAPER_TORQUE_LIMIT."""
    return _paper_path("paper-vertical-limits", "vertical", count=count, limited=True)


def workspace_case(name: str, *, resolution: int, ring: int | None) -> Case:
    """The dual arm over a ``resolution`` × ``resolution`` grid of the box both arms reach: the paper's load, or (``ring``)
    that many unit loads around the circle."""
    mechanism = DualArm2R.paper()
    box = reachable_box(mechanism, (-3.0, 4.0, -4.0, 3.0))
    points, axes = grid_points((box[0], box[1], resolution), (box[2], box[3], resolution))
    if ring is None:
        loads, labels = np.array([PAPER_WRENCH]), (wrench_label(PAPER_WRENCH),)
        what = "w = (1, 2)"
    else:
        loads, labels = load_ring(ring)
        what = f"a ring of {ring} unit loads"
    return Case(
        name=name,
        description=f"dual arm, {resolution} × {resolution} grid over the box both arms reach, {what}",
        mechanism=mechanism,
        points=points,
        layout="grid",
        loads=loads,
        load_labels=labels,
        grid_axes=axes,
    )


def paper_workspace(resolution: int = 200) -> Case:
    """The dual arm's workspace grid with the paper's load."""
    return workspace_case("paper-workspace", resolution=resolution, ring=None)


def paper_workspace_ring(resolution: int = 100, directions: int = 8) -> Case:
    """The dual arm's workspace grid with unit loads in ``directions`` directions.

    100 × 100 rather than the 200 × 200 of ``paper-workspace``: the case asks
    how the worst load direction varies over the workspace, which this grid
    resolves, while eight loads on the finer grid made up about half the run
    time and the output of the whole suite.
    """
    return workspace_case("paper-workspace-ring", resolution=resolution, ring=directions)


def platform_path(count: int = 501) -> Case:
    """The 3-RRR platform translating and turning through its home pose."""
    mechanism = PlanarPlatform3RRR.default()
    line, s = line_path((-0.2, -0.1), (0.2, 0.1), count)
    points = np.column_stack([line, 0.3 * np.sin(np.pi * s)])
    wrench = (1.0, 2.0, 0.1)
    return Case(
        name="platform-3rrr-path",
        description="3-RRR platform (r = 6, d = 3) from (−0.2, −0.1) to (0.2, 0.1) turning by up to 0.3 rad, w = (1, 2, 0.1)",
        mechanism=mechanism,
        points=points,
        layout="path",
        loads=np.array([wrench]),
        load_labels=(wrench_label(wrench),),
        parameter=s,
        follow_branch=True,
    )


def cable_grid(resolution: int = 101) -> Case:
    """The cable robot over its frame, holding a unit weight and a ring of loads, with tension bounds."""
    mechanism = CableRobot4.default()
    span = 0.98 * float(np.abs(mechanism.anchors).max())
    points, axes = grid_points((-span, span, resolution), (-span, span, resolution))
    ring, ring_labels = load_ring(8)
    loads = np.vstack([[0.0, 1.0], ring])
    lower = np.full(mechanism.n_actuators, mechanism.min_tension)
    upper = np.full(mechanism.n_actuators, mechanism.max_tension)
    return Case(
        name="cable-robot-grid",
        description=f"4-cable point robot, {resolution} × {resolution} grid over the frame, tensions in "
        f"[{mechanism.min_tension:g}, {mechanism.max_tension:g}], a unit weight and 8 unit loads",
        mechanism=mechanism,
        points=points,
        layout="grid",
        loads=loads,
        load_labels=(wrench_label((0, 1)),) + ring_labels,
        lower=lower,
        upper=upper,
        grid_axes=axes,
    )


def cable_path(count: int = 501) -> Case:
    """The cable robot on a diagonal across its frame, holding a unit weight, with tension bounds."""
    mechanism = CableRobot4.default()
    points, s = line_path((-0.45, -0.4), (0.45, 0.4), count)
    return Case(
        name="cable-robot-path",
        description=f"4-cable point robot from (−0.45, −0.4) to (0.45, 0.4), w = (0, 1), tensions in "
        f"[{mechanism.min_tension:g}, {mechanism.max_tension:g}]",
        mechanism=mechanism,
        points=points,
        layout="path",
        loads=np.array([[0.0, 1.0]]),
        load_labels=(wrench_label((0, 1)),),
        lower=np.full(4, mechanism.min_tension),
        upper=np.full(4, mechanism.max_tension),
        parameter=s,
    )


PAPER_CASES: list[tuple[str, Callable[[], Case], str]] = [
    ("paper-horizontal", paper_horizontal, "Fig. 3: dual arm, horizontal path through case A, w = (1, 2)"),
    ("paper-vertical", paper_vertical, "Fig. 4: dual arm, vertical path through cases C, D, B, w = (1, 2)"),
    ("paper-horizontal-limits", paper_horizontal_limits, "Fig. 3's path with |τ| ≤ 1: limits active and infeasible in places"),
    ("paper-vertical-limits", paper_vertical_limits, "Fig. 4's path with |τ| ≤ 1: limits active and infeasible in places"),
    ("paper-workspace", paper_workspace, "dual arm, 200 × 200 workspace grid, w = (1, 2)"),
    ("paper-workspace-ring", paper_workspace_ring, "dual arm, 100 × 100 workspace grid, 8 unit loads around the circle"),
    ("platform-3rrr-path", platform_path, "3-RRR platform (r = 6, d = 3) on a turning path"),
    ("cable-robot-path", cable_path, "4-cable robot on a diagonal, tension bounds"),
    ("cable-robot-grid", cable_grid, "4-cable robot over its frame, tension bounds, 9 loads"),
]
"""(name, factory, description) of the paper's and the planar built-in cases, in the order ``bench list`` shows."""
