"""Units that do not change the answer (issue 35): the same robot in millimetres instead of metres gives every method
the same tensions (cables) or the same torques times 1000 (revolute joints, N·mm), r and switch-r included, and the same
capacity margin."""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from benchmarks.analysis.workspace import workspace_columns
from benchmarks.mechanisms import CableDrivenPlatform, PlanarPlatform3RRR
from benchmarks.suite.case import Case

MM = 1000.0
EVERY = distributors.names()


def _ipanema(scale: float, count: int = 11) -> Case:
    robot = CableDrivenPlatform.published("IPAnema 2")
    mechanism = CableDrivenPlatform(
        robot.anchors * scale, robot.attachments * scale, min_tension=robot.min_tension, max_tension=robot.max_tension,
        mass=robot.mass, centre_of_mass=robot.centre_of_mass * scale, inertia=robot.inertia * scale**2,
    )  # fmt: skip
    s = np.linspace(0.0, 1.0, count)
    start, end = np.array([-1.0, -0.5, 3.5, 0.2, -0.3, 0.1]), np.array([1.0, 0.5, 2.5, 0.3, 0.0, -0.2])
    points = start + s[:, None] * (end - start)
    points[:, :3] *= scale
    loads = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [5.0, -3.0, 2.0, 1.0 * scale, -0.5 * scale, 0.3 * scale]])
    lower, upper = mechanism.default_limits()
    return Case("ipanema-units", "", mechanism, points, "path", loads, ("a", "b"), lower, upper, parameter=s, weight=True)


def _platform(scale: float, count: int = 11) -> Case:
    mechanism = PlanarPlatform3RRR(base_radius=1.0 * scale, platform_radius=0.3 * scale, link_lengths=(0.7 * scale, 0.6 * scale))
    s = np.linspace(0.0, 1.0, count)
    points = np.column_stack([(-0.2 + 0.4 * s) * scale, (-0.1 + 0.2 * s) * scale, 0.3 * np.sin(np.pi * s)])
    loads = np.array([[1.0, 2.0, 0.1 * scale]])
    limit = np.full(6, 1.5 * scale)  # N·m → N·mm
    return Case("platform-units", "", mechanism, points, "path", loads, ("w",), -limit, limit, parameter=s, follow_branch=True)


@pytest.mark.parametrize(("build", "torque_unit"), [(_ipanema, 1.0), (_platform, MM)])
@pytest.mark.parametrize("name", EVERY)
def test_millimetres_change_no_torque(build, torque_unit, name):
    metres, millimetres = build(1.0), build(MM)
    assert millimetres.length == pytest.approx(MM * metres.length)
    method = distributors.get(name)
    maximum = method.capabilities.max_redundancy
    if maximum is not None and metres.mechanism.n_actuators - metres.mechanism.task_dim > maximum:
        pytest.skip(f"{name} handles r − d ≤ {maximum}")
    answers = []
    for case in (metres, millimetres):
        kinematics = case.kinematics()
        answers.append(
            [method.distribute(kinematics.gamma, case.wrench(k, kinematics=kinematics), case.lower, case.upper)
             for k in range(len(case.loads))]
        )  # fmt: skip
    for first, second in zip(*answers):
        np.testing.assert_array_equal(first.status, second.status)
        ok = first.ok
        np.testing.assert_allclose(
            second.torques[ok] / torque_unit, first.torques[ok], rtol=1e-6, atol=1e-9 * np.abs(first.torques[ok]).max(initial=1)
        )


def test_the_capacity_margin_is_in_newtons_whatever_the_unit():
    metres, millimetres = _ipanema(1.0), _ipanema(MM)
    first = workspace_columns(metres, metres.kinematics())
    second = workspace_columns(millimetres, millimetres.kinematics())
    np.testing.assert_allclose(second["capacity_margin"], first["capacity_margin"], rtol=1e-6, equal_nan=True)
    np.testing.assert_array_equal(second["wrench_feasible_loads"], first["wrench_feasible_loads"])
