"""Timed paths and dynamic loads (issue 35): the time law, waypoint and CSV trajectories, the inertial wrench against an
independent finite-difference Newton–Euler, grids over any coordinates, and the case-file keys that make them."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from benchmarks.mechanisms import CableDrivenPlatform
from benchmarks.mechanisms.cable_platform import rotations
from benchmarks.suite.case import grid_points
from benchmarks.suite.case_files import CaseFileError, load_case_file
from benchmarks.suite.cases import get_case
from benchmarks.suite.trajectories import csv_trajectory, waypoint_trajectory


def test_the_quintic_law_is_rest_to_rest_and_hits_every_waypoint():
    waypoints = np.array([[0.0, 0.0, 1.0, 0.0, 0.0, 0.0], [1.0, -1.0, 2.0, 0.2, 0.1, -0.3], [2.0, 0.0, 2.0, 0.0, 0.0, 0.0]])
    timed = waypoint_trajectory(waypoints, [1.0, 2.0], 0.01)
    assert len(timed.time) == 301 and timed.time[-1] == pytest.approx(3.0)
    for when, pose in zip((0.0, 1.0, 3.0), waypoints):  # every waypoint at its time, at rest
        index = int(np.argmin(np.abs(timed.time - when)))
        np.testing.assert_allclose(timed.poses[index], pose, atol=1e-12)
        np.testing.assert_allclose(timed.velocities[index], 0.0, atol=1e-12)
        np.testing.assert_allclose(timed.accelerations[index], 0.0, atol=1e-9)
    # halfway through a segment: s = 1/2, ṡ = 15/8 per unit time (the quintic's peak speed), s̈ = 0
    index = int(np.argmin(np.abs(timed.time - 0.5)))
    np.testing.assert_allclose(timed.poses[index], (waypoints[0] + waypoints[1]) / 2, atol=1e-12)
    np.testing.assert_allclose(timed.velocities[index], 15 / 8 * (waypoints[1] - waypoints[0]), atol=1e-12)
    # velocities and accelerations agree with finite differences of the poses
    np.testing.assert_allclose(np.gradient(timed.poses[:100], timed.time[:100], axis=0)[5:-5], timed.velocities[5:95], atol=2e-3)


def test_a_csv_trajectory_gives_the_poses_it_lists(tmp_path):
    time = np.linspace(0.0, 2.0, 41)
    poses = np.column_stack([np.sin(time), np.cos(time), 2 + 0 * time, 0.1 * time, 0 * time, -0.2 * time])
    lines = ["t,x,y,z,roll,pitch,yaw"] + [",".join(repr(float(v)) for v in (t, *pose)) for t, pose in zip(time, poses)]
    path = tmp_path / "motion.csv"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    timed = csv_trajectory(path, ("x", "y", "z", "roll", "pitch", "yaw"))
    np.testing.assert_array_equal(timed.poses, poses)
    np.testing.assert_allclose(timed.velocities[:, 0], np.cos(time), atol=3e-3)
    np.testing.assert_allclose(timed.accelerations[5:-5, 0], -np.sin(time[5:-5]), atol=3e-3)
    path.write_text("t,x\n0,1\n", encoding="utf-8")
    with pytest.raises(ValueError, match=r"needs columns \['t', 'x', 'y', 'z', 'roll', 'pitch', 'yaw'\]"):
        csv_trajectory(path, ("x", "y", "z", "roll", "pitch", "yaw"))


def _independent_wrench(mechanism, timed):
    """Newton–Euler from finite differences of R(t) and of the centre of mass: ω from Ṙ Rᵀ, α from ω̇."""
    rotation = rotations(timed.poses[:, 3:])
    time = timed.time
    rate = np.gradient(rotation, time, axis=0, edge_order=2)
    skew = np.einsum("nij,nkj->nik", rate, rotation)  # Ṙ Rᵀ = [ω]×
    omega = np.stack([skew[:, 2, 1], skew[:, 0, 2], skew[:, 1, 0]], axis=1)
    alpha = np.gradient(omega, time, axis=0, edge_order=2)
    centre = timed.poses[:, :3] + np.einsum("nij,j->ni", rotation, mechanism.centre_of_mass)
    acceleration = np.gradient(np.gradient(centre, time, axis=0, edge_order=2), time, axis=0, edge_order=2)
    force = mechanism.mass * acceleration
    world = rotation @ mechanism.inertia @ np.swapaxes(rotation, 1, 2)
    moment = np.einsum("nij,nj->ni", world, alpha) + np.cross(omega, np.einsum("nij,nj->ni", world, omega))
    moment += np.cross(centre - timed.poses[:, :3], force)
    return np.concatenate([force, moment], axis=1)


@pytest.mark.parametrize("robot", ["IPAnema 2", "CoGiRo"])
def test_the_inertial_wrench_is_newton_euler_of_the_same_trajectory(robot):
    mechanism = CableDrivenPlatform.published(robot)
    start, end = (-2.0, -1.0, 4.0, 0.2, -0.4, 0.1), (2.0, 1.0, 2.0, 0.3, 0.0, -0.2)
    timed = waypoint_trajectory([start, end], [1.0], 0.0005)
    wrench = mechanism.inertial_wrench(timed.poses, timed.velocities, timed.accelerations)
    independent = _independent_wrench(mechanism, timed)
    inner = slice(20, -20)  # finite differences lose accuracy at the ends
    scale = np.abs(wrench).max()
    np.testing.assert_allclose(wrench[inner], independent[inner], atol=2e-4 * scale)


def test_the_built_in_cable_path_carries_caspr_timing_and_its_inertia():
    case = get_case("ipanema2-path")
    assert case.time is not None and case.time[-1] == pytest.approx(1.0) and case.count == 101  # traj_1: 1 s
    # the inertial force peaks at 2.97 times the platform's weight (10 kg)
    assert np.linalg.norm(case.inertial[:, :3], axis=1).max() / (10 * 9.81) == pytest.approx(2.968, abs=1e-3)
    task = case.task_wrench(0)
    np.testing.assert_allclose(task, case.mechanism.weight_wrench(case.points) + case.inertial)


def test_a_grid_over_orientation_varies_the_coordinates_it_names():
    points, (roll, pitch) = grid_points((-0.5, 0.5, 3), (-0.2, 0.2, 5), (0.0, 0.0, 3.0, 0.1), (3, 4))
    assert points.shape == (15, 6)
    np.testing.assert_array_equal(points[:, :3], np.broadcast_to([0.0, 0.0, 3.0], (15, 3)))
    np.testing.assert_array_equal(points[:, 5], 0.1)
    np.testing.assert_array_equal(points[:3, 3], roll) and np.testing.assert_array_equal(points[::3, 4], pitch)
    case = get_case("ipanema2-orientation-grid")
    assert case.grid_coordinates == (3, 4) and np.ptp(case.points[:, 3]) == pytest.approx(1.0)


CABLE_PARAMETERS = textwrap.dedent(
    """
    [case.parameters]
    anchors = [[-4, 3, 5], [4, 3, 5], [4, -3, 5], [-4, -3, 5], [-4, 3, 1], [4, 3, 1], [4, -3, 1], [-4, -3, 1]]
    attachments = [[-0.3, 0.2, 0.1], [0.3, 0.2, 0.1], [0.3, -0.2, 0.1], [-0.3, -0.2, 0.1],
                   [-0.3, 0.2, -0.1], [0.3, 0.2, -0.1], [0.3, -0.2, -0.1], [-0.3, -0.2, -0.1]]
    min_tension = 1.0
    max_tension = 3000.0
    mass = 10.0
    inertia = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    """
)


def _cable_file(tmp_path, path: str, extra: str = "dynamics = true") -> str:
    head = '[[case]]\nname = "timed"\nmechanism = "cable-platform"\n'
    text = f"{head}path = {path}\nloads = [[0, 0, 0, 0, 0, 0]]\nweight = true\n{extra}\n"
    file = tmp_path / "timed.toml"
    file.write_text(text + CABLE_PARAMETERS, encoding="utf-8")
    return file


def test_case_files_take_waypoints_durations_csv_and_dynamics(tmp_path):
    waypoints = (
        "{ waypoints = [[0, 0, 3, 0, 0, 0], [1, 0, 3, 0, 0, 0.2], [1, 1, 2.5, 0, 0, 0]], durations = [1.0, 0.5], time_step = 0.05 }"
    )
    (case,) = load_case_file(_cable_file(tmp_path, waypoints))
    assert case.count == 31 and case.time[-1] == pytest.approx(1.5) and case.inertial is not None
    expected = waypoint_trajectory([[0, 0, 3, 0, 0, 0], [1, 0, 3, 0, 0, 0.2], [1, 1, 2.5, 0, 0, 0]], [1.0, 0.5], 0.05)
    np.testing.assert_array_equal(case.points, expected.poses)
    (tmp_path / "motion.csv").write_text(
        "t,x,y,z,roll,pitch,yaw\n" + "".join(f"{t},{t},0,3,0,0,0\n" for t in np.linspace(0, 1, 11)), encoding="utf-8"
    )
    (from_csv,) = load_case_file(_cable_file(tmp_path, '{ csv = "motion.csv" }'))
    np.testing.assert_allclose(from_csv.points[:, 0], np.linspace(0, 1, 11)) and np.testing.assert_allclose(
        from_csv.time, from_csv.points[:, 0]
    )
    with pytest.raises(CaseFileError, match=r"dynamics: expected false, or a timed path"):
        load_case_file(_cable_file(tmp_path, "{ start = [0, 0, 3, 0, 0, 0], end = [1, 0, 3, 0, 0, 0], points = 5 }"))
    with pytest.raises(CaseFileError, match=r"path.durations: expected 2 durations"):
        load_case_file(
            _cable_file(tmp_path, "{ waypoints = [[0, 0, 3, 0, 0, 0], [1, 0, 3, 0, 0, 0], [1, 1, 3, 0, 0, 0]], durations = [1.0] }")
        )


def test_case_files_grid_over_any_two_coordinates(tmp_path):
    grid = "{ yaw = [-0.3, 0.3, 3], pitch = [-0.2, 0.2, 2], fixed = [0, 0, 3, 0] }"
    text = f'[[case]]\nname = "turned"\nmechanism = "cable-platform"\ngrid = {grid}\nloads = [[0, 0, 0, 0, 0, 0]]\nweight = true\n'
    file = tmp_path / "turned.toml"
    file.write_text(text + CABLE_PARAMETERS, encoding="utf-8")
    (case,) = load_case_file(file)
    assert case.grid_coordinates == (4, 5) and case.count == 6
    # the coordinate that comes first in the mechanism's order varies fastest (as x before y)
    np.testing.assert_allclose(case.points[:, 4], [-0.2, 0.2] * 3)
    np.testing.assert_allclose(case.points[:, 5], [-0.3, -0.3, 0.0, 0.0, 0.3, 0.3])
    np.testing.assert_array_equal(case.points[:, 3], 0.0) and np.testing.assert_array_equal(case.points[:, 2], 3.0)


def test_a_cable_case_that_gives_one_bound_keeps_the_robots_other(tmp_path):
    """Only ``lower`` given: the upper bound stays the robot's max_tension (it was dropped, and every tension method
    then said INVALID for want of finite bounds)."""
    path = "path = { start = [0, 0, 3, 0, 0, 0], end = [0.1, 0, 3, 0, 0, 0], points = 3 }\n"
    text = '[[case]]\nname = "floor"\nmechanism = "cable-platform"\n' + path
    file = tmp_path / "floor.toml"
    file.write_text(text + "loads = [[0, 0, 0, 0, 0, 0]]\nweight = true\nlower = 25.0\n" + CABLE_PARAMETERS, encoding="utf-8")
    (case,) = load_case_file(file)
    robot_lower, robot_upper = case.mechanism.default_limits()
    np.testing.assert_array_equal(case.lower, 25.0)
    np.testing.assert_array_equal(case.upper, robot_upper)
    assert np.isfinite(case.upper).all() and not np.array_equal(case.lower, robot_lower)
