"""Built-in cases on spatial mechanisms from real robot models (issue 14): a three-finger grasp, a quadruped standing,
two arms carrying a box, each on a path and a grid.

Every case carries the object's (or body's) weight at each pose (``weight = True``) and, as further loads,
disturbances on top of it; the torque limits are the published ones of :mod:`benchmarks.mechanisms.urdf.robots`.
The TriFinger and Solo12 cases have point contacts with friction cones, which the runner hands to every distributor.
"""

from __future__ import annotations

import numpy as np

from benchmarks.mechanisms.cable_platform import GRAVITY
from benchmarks.mechanisms.spatial import SpatialMechanism
from benchmarks.mechanisms.urdf.robots import (
    ALLEGRO_TORQUE,
    PANDA_TORQUE,
    SOLO12_MASS,
    SOLO12_TORQUE,
    TRIFINGER_TORQUE,
    UR5_TORQUE,
    allegro_hand,
    dual_panda,
    dual_ur5,
    solo12,
    trifinger,
)
from benchmarks.mechanisms.urdf.statics import task_dimension
from benchmarks.suite.cable_cases import weight_disturbances
from benchmarks.suite.case import Case, grid_points, line_path
from benchmarks.suite.trajectories import waypoint_trajectory

PATH_POINTS = 101
GRID_SIZE = 11

SLOW_PATH = (
    "a generic per-instance path (5–20 ms per instance at d = 6): minutes per case over all loads; the same problem runs "
    "here through qp, qp-quadprog, qp-daqp and qp-batched (the QP) or socp (the SOCP)"
)
SKIP_SLOW = {name: SLOW_PATH for name in ("qp-osqp", "qp-clarabel", "qp-cvxpy", "socp-cvxpy")}

MANY_SETS = (
    "924 primary sets at r = 12, d = 6: r_S needs the singular values of every 6 × 6 Γ_S, 0.4–1.0 ms per instance "
    "(compiled), about 9 CPU-s over the four r = 12 cases with the continuity check's refinements, which would take "
    "bench run --all past 60 s; mu, mu2, mu-adjugate and eq15-as-printed give eqs. (14) and (15) here through compiled "
    "LU, switch-mu the switching scheme"
)
SKIP_MANY_SETS = {name: MANY_SETS for name in ("r", "switch-r")}
"""The r = 12 cases also leave out the two methods weighted by r_S, whose singular values of each of the 924 sets cost
0.4–1.0 ms per instance (measured here; :mod:`distributors.kernels.geometry.singular_values`)."""
"""The generic per-instance paths (cvxpy, OSQP, Clarabel through qpsolvers) are left out, as on the cable cases; the
same problems run here through qp, qp-quadprog, qp-daqp and socp."""


def _shape(mechanism: SpatialMechanism) -> str:
    """'r = 12, d = 6' and, for chains with self-motions, where d comes from; with the chains' weight, that too."""
    widths = mechanism.chain_widths
    task = task_dimension(widths)
    extra = "" if task in (None, 6) else f" (6 + {task - 6} self-motions)"
    weight = ", with the chains' own weight" if mechanism.chain_weight else ", weightless chains"
    return f"r = {mechanism.n_actuators}, d = {task or '6'}{extra}{weight}"


def _case(
    name: str,
    mechanism: SpatialMechanism,
    limit,
    loads,
    labels,
    what: str,
    *,
    path=None,
    grid=None,
    skip=None,
    count=None,
    duration: float | None = None,
    extra: tuple[str, ...] = (),
) -> Case:
    upper = (
        np.broadcast_to(np.asarray(limit, dtype=float), (mechanism.n_actuators,)).copy()
        if np.ndim(limit) == 0
        else np.tile(limit, len(mechanism.chains))
    )
    lower = -upper
    limits = f"|τ| ≤ {sorted(set(upper.tolist()))} N·m"
    if path is not None:
        points, s = line_path(*path, count or PATH_POINTS)
        timing = {}
        if duration is not None:  # rest to rest in ``duration`` s (quintic), with the object's inertial wrench
            timed = waypoint_trajectory(list(path), [duration], duration / ((count or PATH_POINTS) - 1))
            points, s = timed.poses, timed.parameter
            inertial = mechanism.inertial_wrench(timed.poses, timed.velocities, timed.accelerations)
            timing = {"time": timed.time, "inertial": inertial}
            what = f"{what} in {duration:g} s (quintic, rest to rest; with the object's inertia)"
        description = f"{mechanism.name} ({_shape(mechanism)}), {what}, {len(loads)} loads, {limits}"
        return Case(name, description, mechanism, points, "path", loads, labels, lower, upper, parameter=s, follow_branch=True,
                    weight=True, skip={**SKIP_SLOW, **(skip or {})}, distributors=extra, **timing)  # fmt: skip
    (x0, x1), (y0, y1), fixed = grid
    points, axes = grid_points((x0, x1, GRID_SIZE), (y0, y1, GRID_SIZE), fixed)
    description = (
        f"{mechanism.name} ({_shape(mechanism)}), {GRID_SIZE} × {GRID_SIZE} grid of x, y at z = {fixed[0]:g}, "
        f"level, {len(loads)} loads, {limits}"
    )
    return Case(name, description, mechanism, points, "grid", loads, labels, lower, upper, grid_axes=axes, weight=True,
                skip={**SKIP_SLOW, **(skip or {})}, distributors=extra)  # fmt: skip


def _trifinger_loads():
    return weight_disturbances(0.2, 0.005)


FINER_PYRAMIDS = ("qp-cones(facets=8)", "min-max-cones(facets=8)")
"""Beside the 4-facet pyramids, the TriFinger cases run 8 facets, so that the report shows what the facet count does
(the 4-facet pyramid fails 146 of the path's 909 instances the exact cones solve, 8 facets none)."""

TRIFINGER_PATH_SECONDS = 0.3
"""A quick turn and lift: the cube's inertia peaks at about a sixth of its weight."""
PANDA_PATH_SECONDS = 0.8


def trifinger_path() -> Case:
    """The cube moves 2 cm and rises 1.5 cm while it turns by up to 0.25 rad, in 0.3 s."""
    loads, labels = _trifinger_loads()
    path = ((-0.01, 0.0, 0.055, 0.0, 0.0, -0.1), (0.01, 0.005, 0.07, 0.1, 0.05, 0.15))
    return _case("trifinger-cube-path", trifinger(), TRIFINGER_TORQUE, loads, labels, "the cube moved and turned", path=path,
                 duration=TRIFINGER_PATH_SECONDS, extra=FINER_PYRAMIDS)  # fmt: skip


def trifinger_grid() -> Case:
    """The cube over ±1.5 cm in x and y at 6 cm, level."""
    loads, labels = _trifinger_loads()
    grid = ((-0.015, 0.015), (-0.015, 0.015), (0.06, 0.0, 0.0, 0.0))
    return _case("trifinger-cube-grid", trifinger(), TRIFINGER_TORQUE, loads, labels, "cube positions", grid=grid,
                 extra=FINER_PYRAMIDS)  # fmt: skip


def _solo_loads():
    weight = 0.1 * SOLO12_MASS * GRAVITY
    return weight_disturbances(round(weight, 3), 0.5)


def solo12_path() -> Case:
    """With the feet fixed, the body sways 6 cm forward, 4 cm sideways, lowers 4 cm, and rolls, pitches and yaws a little."""
    loads, labels = _solo_loads()
    path = ((-0.03, -0.02, 0.24, 0.05, 0.0, 0.0), (0.03, 0.02, 0.20, -0.05, 0.05, 0.1))
    what = "the body swaying and lowering, feet fixed"
    return _case("solo12-stance-path", solo12(), SOLO12_TORQUE, loads, labels, what, path=path, skip=SKIP_MANY_SETS)


def solo12_grid() -> Case:
    """The body over ±5 cm in x and ±4 cm in y at 22 cm, level, feet fixed."""
    loads, labels = _solo_loads()
    grid = ((-0.05, 0.05), (-0.04, 0.04), (0.22, 0.0, 0.0, 0.0))
    return _case("solo12-stance-grid", solo12(), SOLO12_TORQUE, loads, labels, "body positions, feet fixed", grid=grid,
                 skip=SKIP_MANY_SETS)  # fmt: skip


def _box_loads():
    return weight_disturbances(3.0, 1.0)


def dual_ur5_path() -> Case:
    """The box is carried 15 cm forward, 20 cm sideways and 15 cm up while it yaws by 0.2 rad."""
    loads, labels = _box_loads()
    path = ((0.35, -0.1, 0.25, 0.0, 0.0, 0.0), (0.5, 0.1, 0.4, 0.0, 0.0, 0.2))
    return _case("dual-ur5-box-path", dual_ur5(), UR5_TORQUE, loads, labels, "the box carried", path=path, skip=SKIP_MANY_SETS)


def dual_ur5_grid() -> Case:
    """The box over x ∈ [0.3, 0.55] m and y ∈ ±0.15 m at 0.3 m, level."""
    loads, labels = _box_loads()
    grid = ((0.3, 0.55), (-0.15, 0.15), (0.3, 0.0, 0.0, 0.0))
    return _case("dual-ur5-box-grid", dual_ur5(), UR5_TORQUE, loads, labels, "box positions", grid=grid, skip=SKIP_MANY_SETS)


def dual_panda_path() -> Case:
    """The box is carried 15 cm forward, 10 cm sideways and 15 cm up while it yaws by 0.2 rad."""
    loads, labels = weight_disturbances(2.0, 1.0)
    path = ((0.0, -0.05, 0.25, 0.0, 0.0, -0.1), (0.15, 0.05, 0.4, 0.0, 0.0, 0.1))
    return _case("dual-panda-box-path", dual_panda(), PANDA_TORQUE, loads, labels, "the box carried", path=path,
                 skip=SKIP_MANY_SETS, duration=PANDA_PATH_SECONDS)  # fmt: skip


def dual_panda_grid() -> Case:
    """The box over x ∈ [−0.1, 0.2] m and y ∈ ±0.1 m at 0.3 m, level."""
    loads, labels = weight_disturbances(2.0, 1.0)
    grid = ((-0.1, 0.2), (-0.1, 0.1), (0.3, 0.0, 0.0, 0.0))
    return _case("dual-panda-box-grid", dual_panda(), PANDA_TORQUE, loads, labels, "box positions", grid=grid,
                 skip=SKIP_MANY_SETS)  # fmt: skip


ALLEGRO_POINTS = 41
"""The hand's path is shorter than the others: at r = 16, d = 10, the paper's averages visit 8,008 primary sets."""


def allegro_motion(mechanism: SpatialMechanism) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The hand's path in its grasp, start and end poses: the object moved 1 cm forward and 1 cm up and yawed by
    0.1 rad from the grasp's centre."""
    centre = mechanism.grasp_centre
    return (*centre, 0.0, 0.0, 0.0), (centre[0] + 0.01, centre[1], centre[2] + 0.01, 0.0, 0.0, 0.1)


def allegro_path() -> Case:
    """The object moves 1 cm forward and 1 cm up and yaws by 0.1 rad in the hand's grasp."""
    mechanism = allegro_hand()
    loads, labels = weight_disturbances(0.2, 0.005)
    path = allegro_motion(mechanism)
    return _case("allegro-grasp-path", mechanism, ALLEGRO_TORQUE, loads, labels, "the object moved in the grasp", path=path,
                 skip=SKIP_MANY_SETS, count=ALLEGRO_POINTS)  # fmt: skip


ALLEGRO_SQUEEZE = 1.0
"""N: the soft grasp's required normal force at every fingertip (its squeeze)."""
ALLEGRO_MARGIN = 0.2
"""The soft grasp's friction margin: the cones use 0.8 of μ."""


def allegro_soft_path() -> Case:
    """The same hand and object with soft fingertips, a squeeze of 1 N and a friction margin of 20 %, moved in 0.5 s."""
    mechanism = allegro_hand(contact="soft", squeeze=ALLEGRO_SQUEEZE, friction_margin=ALLEGRO_MARGIN)
    loads, labels = weight_disturbances(0.2, 0.005)
    path = allegro_motion(mechanism)
    what = f"the object moved in a soft grasp (torsion γ = 4 mm, squeeze {ALLEGRO_SQUEEZE:g} N, friction margin 20 %)"
    return _case("allegro-soft-grasp-path", mechanism, ALLEGRO_TORQUE, loads, labels, what, path=path,
                 skip=SKIP_MANY_SETS, count=ALLEGRO_POINTS, duration=0.5)  # fmt: skip


SPATIAL_CASES = (
    (
        "trifinger-cube-path",
        trifinger_path,
        "TriFinger (3 finger_edu, r = 9, d = 6) holding a cube, moved and turned; friction 0.5",
    ),
    ("trifinger-cube-grid", trifinger_grid, "TriFinger holding a cube over x, y; friction 0.5"),
    ("solo12-stance-path", solo12_path, "Solo12 standing (r = 12, d = 6), body swaying and lowering; friction 0.6"),
    ("solo12-stance-grid", solo12_grid, "Solo12 standing over body positions; friction 0.6"),
    ("dual-ur5-box-path", dual_ur5_path, "two UR5 (r = 12, d = 6) carrying a box rigidly"),
    ("dual-ur5-box-grid", dual_ur5_grid, "two UR5 holding a box over x, y"),
    ("dual-panda-box-path", dual_panda_path, "two Franka Panda (7 joints each: r = 14, d = 8) carrying a box rigidly"),
    ("dual-panda-box-grid", dual_panda_grid, "two Franka Panda holding a box over x, y"),
    ("allegro-grasp-path", allegro_path, "an Allegro hand (4 fingers of 4 joints: r = 16, d = 10) holding an object; friction 0.8"),
    ("allegro-soft-grasp-path", allegro_soft_path, "the Allegro hand with soft fingertips, a squeeze and a friction margin, timed"),
)
"""(name, factory, description) of the built-in spatial cases, registered by :mod:`benchmarks.suite.cases`."""
