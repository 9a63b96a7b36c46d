"""Built-in cases on the published cable robots (issue: cable-driven parallel robots), on paths and grids.

Each robot takes the tension bounds of its model file. The spatial robots
carry their platform's weight (:meth:`CableDrivenPlatform.weight_wrench`, which
changes with the orientation because the centre of mass is off the origin)
and, as further loads, the weight plus a disturbance of a tenth of it along
each of ±x, ±y and ±z. The planar KNTU robot lies flat: its loads are a ring
of in-plane forces. The spatial paths are CASPR's timed trajectories of the same
robots (its quintic splines run along the straight segment between their rest
points in the file's time, 1 s and 2 s), and their loads carry the platform's
inertial wrench along them (:mod:`benchmarks.mechanisms.rigid_body`) beside the
weight. ``ipanema2-orientation-grid`` sweeps roll and pitch.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from benchmarks.mechanisms.cable_platform import GRAVITY, CableDrivenPlatform
from benchmarks.suite.case import Case, grid_points, line_path, load_ring
from benchmarks.suite.trajectories import waypoint_trajectory

PATH_POINTS = 101
GRID_SIZE = (31, 23)

SLOW_AT_D6 = (
    "a generic per-instance QP path: 5–20 ms per instance on these 8-cable, 6-DoF problems (many of them infeasible), "
    "minutes per case; the same QP runs here through qp, qp-quadprog, qp-daqp and qp-batched"
)
SKIP_SLOW = {name: SLOW_AT_D6 for name in ("qp-osqp", "qp-clarabel", "qp-cvxpy")}
"""The cable cases leave out the generic QP paths (measured on a full run of them: 185 s, 51 s and 19 s)."""


def weight_disturbances(force: float, moment: float | None = None) -> tuple[np.ndarray, tuple[str, ...]]:
    """Six-dimensional loads: the weight alone (added per pose), then the weight plus ±``force`` along x, y and z,
    and (given ``moment``) the weight plus ±``moment`` about z."""
    loads, labels = [np.zeros(6)], ["weight"]
    pushes = [(axis, f"{name}", force, "N") for axis, name in enumerate("xyz")]
    if moment is not None:
        pushes.append((5, "about z", moment, "N·m"))
    for axis, name, size, unit in pushes:
        for sign in (1.0, -1.0):
            load = np.zeros(6)
            load[axis] = sign * size
            loads.append(load)
            labels.append(f"weight {'+' if sign > 0 else '−'}{size:g} {unit} {name}")
    return np.array(loads), tuple(labels)


def _spatial_loads(mechanism: CableDrivenPlatform) -> tuple[np.ndarray, tuple[str, ...]]:
    """The weight alone, then the weight plus 10 % of it along ±x, ±y, ±z (the weight itself is added per pose)."""
    return weight_disturbances(0.1 * mechanism.mass * GRAVITY)


def _spatial_case(robot: str, name: str, start, end, *, grid: tuple | None = None, duration: float = 1.0) -> Case:
    mechanism = CableDrivenPlatform.published(robot)
    loads, labels = _spatial_loads(mechanism)
    lower, upper = mechanism.default_limits()
    bounds = f"tensions in [{mechanism.min_tension:g}, {mechanism.max_tension:g}] N"
    if grid is None:
        timed = waypoint_trajectory([start, end], [duration], duration / (PATH_POINTS - 1))
        description = (
            f"{robot} (r = 8, d = 6) on CASPR's path from {list(start)} to {list(end)} in {duration:g} s (quintic, rest to "
            f"rest), with the platform's inertial load, weight and 6 disturbances, {bounds}"
        )
        return Case(
            name,
            description,
            mechanism,
            timed.poses,
            "path",
            loads,
            labels,
            lower,
            upper,
            parameter=timed.parameter,
            weight=True,
            skip=dict(SKIP_SLOW),
            time=timed.time,
            inertial=mechanism.inertial_wrench(timed.poses, timed.velocities, timed.accelerations),
        )
    (x0, x1), (y0, y1), fixed, *turned = grid
    coordinates = turned[0] if turned else (0, 1)
    size = GRID_SIZE if not turned else (ORIENTATION_GRID, ORIENTATION_GRID)
    points, axes = grid_points((x0, x1, size[0]), (y0, y1, size[1]), fixed, coordinates)
    if turned:
        names = mechanism.coordinate_names
        where = f"grid of {names[coordinates[0]]}, {names[coordinates[1]]} at {dict(zip(_others(names, coordinates), fixed))}"
    else:
        where = f"grid of x, y at z = {fixed[0]:g}, level"
    description = f"{robot} (r = 8, d = 6), {size[0]} × {size[1]} {where}, weight and 6 disturbances, {bounds}"
    return Case(
        name, description, mechanism, points, "grid", loads, labels, lower, upper, grid_axes=axes, weight=True,
        skip=dict(SKIP_SLOW), grid_coordinates=coordinates,
    )  # fmt: skip


ORIENTATION_GRID = 15
"""Points per axis of the orientation sweep."""


def _others(names: tuple[str, ...], coordinates: tuple[int, int]) -> list[str]:
    return [name for index, name in enumerate(names) if index not in coordinates]


def ipanema_path() -> Case:
    """IPAnema 2 along CASPR's 'traj_1' (1 s): it moves 4.9 m and turns by up to 0.4 rad; its inertia reaches 2.97 times
    its weight."""
    return _spatial_case("IPAnema 2", "ipanema2-path", (-2.0, -1.0, 4.0, 0.2, -0.4, 0.1), (2.0, 1.0, 2.0, 0.3, 0.0, -0.2))


def ipanema_grid() -> Case:
    """IPAnema 2 over x, y at CASPR's initial height z = 3, level."""
    return _spatial_case("IPAnema 2", "ipanema2-grid", None, None, grid=((-3.6, 3.6), (-2.7, 2.7), (3.0, 0.0, 0.0, 0.0)))


def ipanema_orientation_grid() -> Case:
    """IPAnema 2 turned over roll and pitch (±0.5 rad) at the workspace's centre (0, 0, 3), yaw 0: a rotation sweep."""
    grid = ((-0.5, 0.5), (-0.5, 0.5), (0.0, 0.0, 3.0, 0.0), (3, 4))
    return _spatial_case("IPAnema 2", "ipanema2-orientation-grid", None, None, grid=grid)


SLACK_START = (0.0, 0.0, 3.0, 0.0, 0.0, 0.0)
SLACK_END = (2.4, 1.6, 3.0, 0.0, 0.0, 0.0)
SLACK_SECONDS = 2.0


def ipanema_slack_path(end: tuple[float, ...] = SLACK_END) -> Case:
    """IPAnema 2 from the centre of its frame toward the corner (4, 3), level at z = 3, in 2 s: cable 8 (lower, at the
    far corner) goes slack on the way, so the closed form leaves its bounds and the improved closed form clamps it.

    ``end`` is the built-in case's by default; :mod:`benchmarks.analysis.variants` aims at the other corners and
    heights to measure the continuity claim again.
    """
    case = _spatial_case("IPAnema 2", "ipanema2-slack-path", SLACK_START, end, duration=SLACK_SECONDS)
    description = (
        f"IPAnema 2 (r = 8, d = 6) from the centre of its frame {list(SLACK_START[:3])} toward a corner, to "
        f"{list(end[:3])} level in {SLACK_SECONDS:g} s (quintic, rest to rest), with the platform's inertial load, "
        "weight and 6 disturbances. Our path, not CASPR's: chosen so that every instance stays wrench-feasible while "
        "a lower cable at the far corner goes slack on the way (cable 8 at s ≈ 0.75–0.85 on the built-in path), where "
        f"the closed form leaves its bounds and the improved closed form switches regime (clamps it); tensions in "
        f"[{case.lower[0]:g}, {case.upper[0]:g}] N"
    )
    return dataclasses.replace(case, description=description)


def cogiro_path() -> Case:
    """CoGiRo along the first segment of CASPR's 'general_1' (2 s)."""
    start, end = (-3.0, -1.0, 2.0, -0.5, 0.2, 0.3), (2.0, -3.0, 4.0, 0.2, -0.1, 0.1)
    return _spatial_case("CoGiRo", "cogiro-path", start, end, duration=2.0)


def cogiro_grid() -> Case:
    """CoGiRo over x, y at CASPR's initial height z = 2, level."""
    return _spatial_case("CoGiRo", "cogiro-grid", None, None, grid=((-6.8, 6.8), (-5.0, 5.0), (2.0, 0.0, 0.0, 0.0)))


def _kntu_case(name: str, where: str, points: np.ndarray, layout: str, **placement) -> Case:
    """A KNTU planar case: its bounds, 8 in-plane forces of 10 N (the robot lies flat: no weight in its plane)."""
    mechanism = CableDrivenPlatform.published("KNTU planar")
    ring, ring_labels = load_ring(8, magnitude=10.0)
    loads = np.column_stack([ring, np.zeros(len(ring))])
    labels = tuple(label.replace("ring", "10 N at") for label in ring_labels)
    lower, upper = mechanism.default_limits()
    description = (
        f"KNTU planar cable robot (r = 4, d = 3), {where}, 8 in-plane forces of 10 N, "
        f"tensions in [{mechanism.min_tension:g}, {mechanism.max_tension:g}] N"
    )
    return Case(name, description, mechanism, points, layout, loads, labels, lower, upper, skip=dict(SKIP_SLOW), **placement)


def kntu_path() -> Case:
    """The KNTU planar robot along CASPR's 'general_1'."""
    points, s = line_path((0.3, 0.8, 0.1), (0.7, 0.2, -0.2), PATH_POINTS)
    return _kntu_case("kntu-planar-path", "on CASPR's path from (0.3, 0.8, 0.1) to (0.7, 0.2, −0.2)", points, "path", parameter=s)


def kntu_grid() -> Case:
    """The KNTU planar robot over its frame at φ = 0."""
    points, axes = grid_points((-0.95, 0.95, 41), (-0.9, 0.9, 41), (0.0,))
    return _kntu_case("kntu-planar-grid", "41 × 41 grid over its frame at φ = 0", points, "grid", grid_axes=axes)


CABLE_CASES = (
    ("ipanema2-path", ipanema_path, "IPAnema 2 (8 cables, 6-DoF) on CASPR's traj_1 in 1 s: inertia, weight and disturbances"),
    (
        "ipanema2-slack-path",
        ipanema_slack_path,
        "IPAnema 2 toward a corner in 2 s: a cable goes slack and the closed forms switch regime",
    ),
    ("ipanema2-grid", ipanema_grid, "IPAnema 2 over x, y at z = 3, weight and disturbances"),
    ("ipanema2-orientation-grid", ipanema_orientation_grid, "IPAnema 2 turned over roll and pitch at (0, 0, 3)"),
    ("cogiro-path", cogiro_path, "CoGiRo (8 cables, 6-DoF) on CASPR's general_1 in 2 s: inertia, weight and disturbances"),
    ("cogiro-grid", cogiro_grid, "CoGiRo over x, y at z = 2, weight and disturbances"),
    ("kntu-planar-path", kntu_path, "KNTU planar (4 cables, 3-DoF) on CASPR's general_1, 8 forces"),
    ("kntu-planar-grid", kntu_grid, "KNTU planar over its frame, 8 forces"),
)
"""(name, factory, description) of the built-in cable cases, registered by :mod:`benchmarks.suite.cases`."""
