"""The μ-weighted averages at kinematic singularities, through the chains' forces (issue 13, §4).

Checks: the force formulation gives the same τ as Γ wherever Γ is finite; the
determinant identity det M_S = ± det Γ_S · det K it rests on; at case A of the
paper's path 1, and at an extended chain of the 3-RRR platform, the value equals
the limits of the Γ-based methods from either side; the run writes it.
"""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from benchmarks.analysis.singular_points import FORCE_FORM_JUMP_MESSAGE, FORCE_FORM_MESSAGE, evaluate_at_singularities
from benchmarks.mechanisms import DualArm2R, PlanarPlatform3RRR
from benchmarks.run.prepare import prepare_case
from benchmarks.run.runner import distribute_case
from benchmarks.suite.cases import get_case
from distributors.geometry.primary_sets import determinants
from distributors.methods.paper.force_form import force_form_average, set_systems

PAPER = DualArm2R.paper()
PLATFORM = PlanarPlatform3RRR.default()
PAPER_LOAD = np.array([1.0, 2.0])
METHODS = ("mu", "mu2", "mu-adjugate", "min-norm")


def _regular_points(mechanism, rng, count, low, high):
    points = rng.uniform(low, high, size=(20 * count, len(low)))
    kinematics = mechanism.gamma(points)
    keep = kinematics.valid & (np.nan_to_num(kinematics.chain_rcond, nan=0).min(axis=1) > 0.05)
    return points[keep][:count]


@pytest.mark.parametrize(
    "mechanism, low, high",
    [(PAPER, (-0.5, -0.5), (1.5, 1.5)), (PLATFORM, (-0.3, -0.3, -0.4), (0.3, 0.3, 0.4))],
    ids=["dual-arm", "3-RRR"],
)
@pytest.mark.parametrize("name", METHODS)
def test_force_form_equals_gamma_form_at_regular_points(mechanism, low, high, name, rng):
    points = _regular_points(mechanism, rng, 40, low, high)
    assert len(points) >= 20
    kinematics = mechanism.gamma(points)
    wrench = rng.normal(size=(len(points), mechanism.task_dim))
    distributor = distributors.get(name)
    expected = distributor.distribute(kinematics.gamma, wrench)
    found = force_form_average(
        *mechanism.force_maps(kinematics, np.arange(len(points))), wrench, power=distributor.force_form_power()
    )
    assert (found.status == distributors.Status.OK).all()
    scale = np.abs(expected.torques).max(axis=1, keepdims=True)
    np.testing.assert_allclose(found.torques / scale, expected.torques / scale, atol=1e-10)
    assert found.residual.max() <= 1e-12 * max(1.0, np.abs(wrench).max())


def test_set_determinants_are_gamma_determinants_times_det_k(rng):
    """det M_S = ± det Γ_S · det K, with K = [A; P] the joint map: the factor that cancels from the μ weights."""
    points = _regular_points(PLATFORM, rng, 10, (-0.3, -0.3, -0.4), (0.3, 0.3, 0.4))
    kinematics = PLATFORM.gamma(points)
    torque_map, passive_map, grasp_map = PLATFORM.force_maps(kinematics, np.arange(len(points)))
    joint_map = np.concatenate([torque_map, passive_map], axis=1)
    systems = np.linalg.det(set_systems(torque_map, passive_map, grasp_map))
    expected = determinants(kinematics.gamma) * np.linalg.det(joint_map)[:, None]
    np.testing.assert_allclose(np.abs(systems), np.abs(expected), rtol=1e-9, atol=1e-12 * np.abs(expected).max())


def _paper_path_point(x):
    return PAPER.gamma(np.array([[x, 0.1]]), ordered=False)


@pytest.mark.parametrize("name", METHODS)
def test_value_at_case_a_is_the_limit_from_both_sides(name):
    distributor = distributors.get(name)
    at = _paper_path_point(0.0)
    assert at.kinematic_singular[0] and distributor.distribute(at.gamma, PAPER_LOAD).status[0] == distributors.Status.INVALID
    value = force_form_average(*PAPER.force_maps(at, np.array([0])), PAPER_LOAD, power=distributor.force_form_power()).torques[0]
    for side in (-1.0, 1.0):
        near = [distributor.distribute(_paper_path_point(side * h).gamma, PAPER_LOAD).torques[0] for h in (1e-3, 1e-4, 1e-5, 1e-6)]
        errors = [np.abs(torques - value).max() for torques in near]
        assert errors[-1] <= 1e-5, (side, errors)  # the error is linear in the distance (about 1.7 h here)
        assert all(a > 5 * b for a, b in zip(errors, errors[1:])) or errors[0] <= 1e-12  # converging as the point nears A


def test_value_at_case_a_matches_the_reviewers_independent_number():
    """The issue's own computation of the limit of eq. (14) with ρ = μ at x = 0: about (−0.120, −0.421, −0.542, 0.542)."""
    value = force_form_average(*PAPER.force_maps(_paper_path_point(0.0), np.array([0])), PAPER_LOAD, power=1.0).torques[0]
    np.testing.assert_allclose(value, [-0.120, -0.421, -0.542, 0.542], atol=1e-3)


def _extended_platform(direction_deg: float, phi: float):
    """A pose of the 3-RRR platform with chain 1 fully extended along ``direction_deg`` from its base, and that direction."""
    direction = np.array([np.cos(np.radians(direction_deg)), np.sin(np.radians(direction_deg))])
    chain = PLATFORM.chains[0]
    attachment = np.array(chain.base) + sum(chain.link_lengths) * direction
    rotation = np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
    pose = np.array([*(attachment - rotation @ np.array(chain.attachment)), phi])
    angles = PLATFORM.inverse_kinematics(pose[None])[0]
    theta1 = np.radians(direction_deg)
    angles[0, :3] = (theta1, 0.0, phi - theta1)  # exactly extended; rounding in the inverse kinematics would miss it
    np.testing.assert_allclose(PLATFORM.forward(angles)[0], [pose] * 3, atol=1e-12)
    return pose, direction, PLATFORM.gamma_at(angles)


PLATFORM_LOAD = np.array([0.3, -1.0, 0.05])


@pytest.mark.parametrize("name", ["mu", "min-norm"])
def test_value_at_an_extended_platform_chain_is_the_one_sided_limit(name):
    """Beyond an extended chain the pose is unreachable: only the limit from inside exists, approached as sin θ₂ ~ √ε."""
    pose, direction, at = _extended_platform(-100.0, 0.1)
    assert at.reachable[0] and at.kinematic_singular[0]
    distributor = distributors.get(name)
    value = force_form_average(*PLATFORM.force_maps(at, np.array([0])), PLATFORM_LOAD, power=distributor.force_form_power())
    assert value.status[0] == distributors.Status.OK and value.info["one_sided_jump"][0] <= 1e-12
    errors = []
    for epsilon in (1e-6, 1e-8, 1e-10, 1e-12):
        near = PLATFORM.gamma(np.array([[*(pose[:2] - epsilon * direction), pose[2]]]))
        errors.append(np.abs(distributor.distribute(near.gamma, PLATFORM_LOAD).torques[0] - value.torques[0]).max())
    assert all(a > 5 * b for a, b in zip(errors, errors[1:])) and errors[-1] <= 1e-5, errors


def test_a_static_singularity_at_the_kinematic_one_is_reported_as_a_jump():
    """The symmetric pose (chain 1 straight down, φ = 0) is also statically singular for some sets: with p = 1 the
    one-sided limit is not the value, but lies within the reported bound, and the run's message says so."""
    pose, direction, at = _extended_platform(-90.0, 0.0)
    value = force_form_average(*PLATFORM.force_maps(at, np.array([0])), PLATFORM_LOAD, power=1.0)
    jump = value.info["one_sided_jump"][0]
    assert jump > 1e-3
    near = PLATFORM.gamma(np.array([[*(pose[:2] - 1e-10 * direction), pose[2]]]))
    error = np.abs(distributors.get("mu").distribute(near.gamma, PLATFORM_LOAD).torques[0] - value.torques[0]).max()
    assert 1e-4 < error <= jump
    result = distributors.get("mu").distribute(at.gamma, PLATFORM_LOAD)
    assert evaluate_at_singularities(at, PLATFORM, distributors.get("mu"), result, PLATFORM_LOAD, None, None) == 1
    assert result.messages[0] == FORCE_FORM_JUMP_MESSAGE and result.status[0] == distributors.Status.OK


def test_force_form_statuses_and_errors():
    maps = PAPER.force_maps(_paper_path_point(0.3), np.array([0]))
    with pytest.raises(distributors.InvalidProblemError, match=r"torque_map \(1, 4, 4\).*wrench \(1, 3\)"):
        force_form_average(*maps, np.ones(3))
    with pytest.raises(distributors.InvalidProblemError, match="power"):
        force_form_average(*maps, PAPER_LOAD, power=0.5)
    torque_map, passive_map, grasp_map = (np.repeat(m, 3, axis=0) for m in maps)
    torque_map = torque_map.copy()
    torque_map[1, 0, 0] = np.nan
    grasp_map = grasp_map.copy()
    grasp_map[2] = 0.0
    found = force_form_average(torque_map, passive_map, grasp_map, PAPER_LOAD)
    assert found.status.tolist() == [distributors.Status.OK, distributors.Status.INVALID, distributors.Status.SINGULAR]
    assert np.isnan(found.torques[1:]).all() and "non-finite" in found.messages[1] and "singular" in found.messages[2]


def test_r_weights_and_limited_methods_have_no_force_form():
    assert distributors.get("r").force_form_power() is None
    assert distributors.get("eq15-as-printed").force_form_power() is None
    assert distributors.get("qp").force_form_power() is None
    assert distributors.get("mu", power=3).force_form_power() == 3.0


def test_the_run_writes_the_value_at_case_a():
    prepared = prepare_case(get_case("paper-horizontal"))
    singular = np.flatnonzero(prepared.kinematics.kinematic_singular)
    assert singular.size == 1
    for name in ("mu", "r"):
        outcome = distribute_case(prepared, distributors.get(name), 0)
        status = outcome.distribution.status[singular[0]]
        message = outcome.distribution.messages[singular[0]]
        if name == "mu":
            assert status == distributors.Status.OK and message == FORCE_FORM_MESSAGE
            assert outcome.distribution.residual[singular[0]] <= 1e-14
        else:
            assert status == distributors.Status.INVALID and message.startswith("kinematic singularity")


def test_the_spatial_force_form_equals_the_gamma_form():
    """The three fingers (d = 6, 84 primary sets, three passive rotations per chain): eq. (14) in the chains' wrenches
    equals eq. (14) through Γ, for μ and μ²."""
    from benchmarks.mechanisms.urdf.robots import trifinger

    mechanism = trifinger(chain_weight=False)
    poses = np.array([[0.0, 0.0, 0.06, 0.0, 0.0, 0.0], [0.004, -0.003, 0.064, 0.05, -0.04, 0.1]])
    kinematics = mechanism.gamma(poses)
    wrench = mechanism.weight_wrench(poses) + np.array([0.1, -0.05, 0.2, 0.001, 0.002, -0.003])
    for name in ("mu", "min-norm"):
        distributor = distributors.get(name)
        expected = distributor.distribute(kinematics.gamma, wrench).torques
        maps = mechanism.force_maps(kinematics, np.arange(len(poses)))
        found = force_form_average(*maps, wrench, power=distributor.force_form_power())
        np.testing.assert_allclose(found.torques, expected, rtol=1e-8, atol=1e-10 * np.abs(expected).max())
