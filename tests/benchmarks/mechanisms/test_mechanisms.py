"""Mechanisms: Γ against eq. (13), finite differences and the general model; Table I; the paper's paths."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.optimize import brentq

from benchmarks.mechanisms import (
    TABLE_I,
    CableRobot4,
    DualArm2R,
    HybridMechanism,
    PlanarChain,
    PlanarPlatform3RRR,
    analyse_singularities,
    crossings,
)

PAPER = DualArm2R.paper()
L1, L2, L3, L4 = PAPER.lengths


def random_reachable_points(mechanism, rng, count, low=(-0.5, -0.5), high=(1.5, 1.5)):
    points = rng.uniform(low, high, size=(4 * count, len(low)))
    kinematics = mechanism.gamma(points)
    keep = kinematics.valid & (np.nan_to_num(kinematics.chain_rcond, nan=0).min(axis=1) > 0.05)
    return points[keep][:count]


def eq13_as_printed(angles):
    """Eq. (13) typed from the paper, entry by entry."""
    t1, t2, t3, t4 = angles
    c1, s1, c12, s12 = np.cos(t1), np.sin(t1), np.cos(t1 + t2), np.sin(t1 + t2)
    c3, s3, c34, s34 = np.cos(t3), np.sin(t3), np.cos(t3 + t4), np.sin(t3 + t4)
    s2, s4 = np.sin(t2), np.sin(t4)
    return np.array(
        [
            [c12 / (L1 * s2), s12 / (L1 * s2)],
            [-(c1 / L2 + c12 / L1) / s2, -(s1 / L2 + s12 / L1) / s2],
            [c34 / (L3 * s4), s34 / (L3 * s4)],
            [-(c3 / L4 + c34 / L3) / s4, -(s3 / L4 + s34 / L3) / s4],
        ]
    )


def table_i_conditions(angles):
    """The left-hand sides of Table I (row E with its minus signs restored)."""
    t1, t2, t3, t4 = angles.T
    t12, t34 = t1 + t2, t3 + t4
    return {
        "1,2": np.sin(t2),
        "1,3": np.sin(t12 - t34),
        "1,4": L4 * np.sin(t12 - t34) + L3 * np.sin(t12 - t3),
        "2,3": L2 * np.sin(t12 - t34) + L1 * np.sin(t1 - t34),
        "2,4": L2 * L4 * np.sin(t12 - t34) + L1 * L4 * np.sin(t1 - t34) + L2 * L3 * np.sin(t12 - t3) + L1 * L3 * np.sin(t1 - t3),
        "3,4": np.sin(t4),
    }


# cleared det Γ_S = factor · Table I expression, derived by expanding the 2×2 determinants of adj(ⁱJ) rows
CLEARED_FACTORS = {"1,2": L1 * L2, "1,3": -L2 * L4, "1,4": L2, "2,3": L4, "2,4": -1.0, "3,4": L3 * L4}


def test_gamma_equals_eq13_as_printed(rng):
    points = random_reachable_points(PAPER, rng, 30)
    kinematics = PAPER.gamma(points)
    for k in range(len(points)):
        np.testing.assert_allclose(kinematics.gamma[k], eq13_as_printed(kinematics.angles[k]), rtol=1e-12)


def test_gamma_by_finite_differences_of_inverse_kinematics(rng):
    points = random_reachable_points(PAPER, rng, 20)
    kinematics = PAPER.gamma(points)
    step = 1e-6
    for direction in range(2):
        offset = np.zeros(2)
        offset[direction] = step
        ahead = PAPER.inverse_kinematics(points + offset, elbows=PAPER.elbows)[0]
        behind = PAPER.inverse_kinematics(points - offset, elbows=PAPER.elbows)[0]
        derivative = (ahead - behind) / (2 * step)
        np.testing.assert_allclose(kinematics.gamma[:, :, direction], derivative, rtol=1e-6, atol=1e-6)


def test_chain_jacobian_by_finite_differences_of_forward_kinematics(rng):
    points = random_reachable_points(PAPER, rng, 10)
    angles = PAPER.inverse_kinematics(points)[0]
    jacobians = PAPER.chain_jacobians(angles)
    step = 1e-6
    for joint in range(4):
        offset = np.zeros(4)
        offset[joint] = step
        derivative = (PAPER.forward(angles + offset) - PAPER.forward(angles - offset)) / (2 * step)
        chain, column = divmod(joint, 2)
        np.testing.assert_allclose(jacobians[:, chain, :, column], derivative[:, chain], atol=1e-8)


def test_general_assembly_gives_the_same_gamma_as_dual_arm(rng):
    general = HybridMechanism(
        [PlanarChain(base=(0.0, -0.3), link_lengths=(1.0, 1.4)), PlanarChain(base=(1.0, -1.0), link_lengths=(1.5, 1.25))],
        task="point",
        elbows=(-1, 1),
    )
    points = random_reachable_points(PAPER, rng, 50)
    np.testing.assert_allclose(general.gamma(points).gamma, PAPER.gamma(points).gamma, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(general.gamma(points).cleared_gamma, PAPER.gamma(points).cleared_gamma, atol=1e-12)


def test_inverse_then_forward_kinematics_returns_the_points(rng):
    points = random_reachable_points(PAPER, rng, 40)
    angles, reachable, _ = PAPER.inverse_kinematics(points)
    assert reachable.all()
    ends = PAPER.forward(angles)
    np.testing.assert_allclose(ends[:, 0], points, atol=1e-12)
    np.testing.assert_allclose(ends[:, 1], points, atol=1e-12)


def test_cleared_determinants_are_table_i_expressions(rng):
    points = random_reachable_points(PAPER, rng, 40)
    kinematics = PAPER.gamma(points)
    analysis = analyse_singularities(PAPER, kinematics)
    conditions = table_i_conditions(kinematics.angles)
    for s, label in enumerate(analysis.set_labels):
        np.testing.assert_allclose(analysis.cleared_det[:, s], CLEARED_FACTORS[label] * conditions[label], atol=1e-12)
        assert analysis.case_labels[s] == TABLE_I[label][0]


@pytest.mark.parametrize("label", ["1,2", "3,4"])
def test_cleared_det_vanishes_where_an_arm_is_extended_or_retracted(label):
    """Cases A and F: sin θ2 = 0 (resp. sin θ4 = 0) on the circles |p − base| = l1 ± l2."""
    chain = 0 if label == "1,2" else 1
    base = np.array(PAPER.chains[chain].base)
    first, second = PAPER.chains[chain].link_lengths
    s = list(TABLE_I).index(label)
    checked = 0
    for radius in (first + second, abs(first - second)):
        angle = np.linspace(0, 2 * np.pi, 200, endpoint=False)
        circle = base + radius * np.stack([np.cos(angle), np.sin(angle)], axis=1)
        kinematics = PAPER.gamma(circle)
        analysis = analyse_singularities(PAPER, kinematics)
        on = kinematics.reachable
        assert np.abs(analysis.cleared_det[on, s]).max() < 1e-6
        assert (analysis.kind[on] == "kinematic").all()
        assert (analysis.nearest_kinematic_chain[on] == chain).all()
        checked += on.sum()
    assert checked > 10


@pytest.mark.parametrize("label", ["1,3", "1,4", "2,3", "2,4"])
def test_det_vanishes_on_each_table_i_zero_set(label, rng):
    """Find points where Table I's condition is 0 (root of the expression along grid segments), then check det Γ_S."""
    xs, ys = np.linspace(-1.0, 2.0, 61), np.linspace(-1.5, 2.0, 71)
    found = 0
    s = list(TABLE_I).index(label)

    def condition_at(point):
        angles = PAPER.inverse_kinematics(point[None])[0]
        return table_i_conditions(angles)[label][0]

    for y in ys[::7]:
        line = np.stack([xs, np.full_like(xs, y)], axis=1)
        kinematics = PAPER.gamma(line)
        values = table_i_conditions(kinematics.angles)[label]
        for k in np.flatnonzero(kinematics.valid[:-1] & kinematics.valid[1:] & (values[:-1] * values[1:] < 0)):
            root_x = brentq(lambda x: condition_at(np.array([x, y])), xs[k], xs[k + 1], xtol=1e-14)
            at_root = PAPER.gamma(np.array([[root_x, y]]))
            analysis = analyse_singularities(PAPER, at_root)
            assert abs(analysis.cleared_det[0, s]) < 1e-10
            assert analysis.static_distance[0, s] < 1e-9
            if TABLE_I[label][1] == "static":
                assert at_root.valid[0]
                assert abs(analysis.det[0, s]) < 1e-9 * np.abs(at_root.gamma[0]).max() ** 2
            else:
                assert analysis.nearest_kinematic[0] < 1e-9
            found += 1
    assert found >= 1, f"no zero of case {TABLE_I[label][0]} found on the grid"


def horizontal_path(count=1001):
    x = np.linspace(-0.5, 0.5, count)
    return np.stack([x, np.full_like(x, 0.1)], axis=1)


def vertical_path(count=1001):
    y = np.linspace(-0.5, 1.5, count)
    return np.stack([np.full_like(y, 0.5), y], axis=1)


def test_horizontal_path_meets_case_a_at_x_zero_and_nothing_else():
    points = horizontal_path()
    kinematics = PAPER.gamma(points, ordered=True)
    assert kinematics.reachable.all()
    found = crossings(PAPER, analyse_singularities(PAPER, kinematics))
    assert [c.case for c in found] == ["A"]
    assert points[int(round(found[0].position)), 0] == pytest.approx(0.0, abs=1e-3)
    assert found[0].kind == "kinematic"
    # exactly at x = 0 the arm is retracted: Γ has no finite value, so the point is masked, not inf
    assert np.flatnonzero(kinematics.kinematic_singular).tolist() == [500]
    assert np.isnan(kinematics.gamma[500]).all() and np.isfinite(kinematics.gamma[np.arange(1001) != 500]).all()
    # the elbow passes through π and its sign flips; arm 2 stays in θ4 > 0
    assert (kinematics.elbow[:500, 0] == -1).all() and (kinematics.elbow[501:, 0] == 1).all()
    assert (kinematics.elbow[:, 1] == 1).all()
    # the unwrapped angles are continuous along the path
    assert np.abs(np.diff(kinematics.angles, axis=0)).max() < 0.01


def test_fixed_elbow_option_keeps_the_sign():
    kinematics = PAPER.gamma(horizontal_path(), ordered=False)
    assert (kinematics.elbow[kinematics.reachable, 0] == -1).all()
    theta2 = kinematics.angles[:, 1]
    assert (theta2 < 0).all()
    slope = np.diff(theta2)
    assert (slope[:499] < 0).all() and (slope[501:] > 0).all()  # reflected at x = 0, not continued


def test_vertical_path_crosses_c_d_b_in_order():
    kinematics = PAPER.gamma(vertical_path(), ordered=False)
    assert kinematics.valid.all()
    assert (kinematics.elbow[:, 0] == -1).all()
    found = crossings(PAPER, analyse_singularities(PAPER, kinematics))
    assert [c.case for c in found] == ["C", "D", "B"]
    assert all(c.kind == "static" for c in found)


@pytest.mark.parametrize("noise", [1.7e-17, -1.7e-17, 0.0])
def test_crossings_are_zeros_of_the_determinant_not_of_its_rounding(rng, noise):
    """det Γ_S of ±1e-17 at s = 0 (a path that starts on the singularity of a set) is a zero whatever its sign, so every
    machine finds the same crossings; a genuine sign change is found where it interpolates; and a set singular all
    along the path (its determinant rounding noise of random sign, its static index ~1e-17) has none."""
    from types import SimpleNamespace

    from benchmarks.mechanisms.singularities import crossings as path_crossings
    from benchmarks.mechanisms.singularities import singular_throughout as throughout

    s = np.linspace(0.0, 1.0, 11)
    starts_singular = np.r_[noise, -0.1 * s[1:]]  # zero (up to rounding) at s = 0, then negative
    changes_sign = s - 0.55  # through zero between points 5 and 6
    regular = 1.0 + s
    singular_throughout = rng.choice([-1.0, 1.0], s.size) * 1e-17  # a sign change at nearly every step
    determinants = np.stack([starts_singular, changes_sign, regular, singular_throughout], axis=1)
    static_distance = np.c_[np.abs(determinants[:, :3]) / 2.0, np.full(s.size, 3e-17)]
    analysis = SimpleNamespace(
        cleared_det=determinants,
        static_distance=static_distance,
        singular_throughout=throughout(static_distance),
        set_labels=["1,2", "1,3", "2,3", "1,4"],
        case_labels=["P", "Q", "R", "S"],
    )
    mechanism = SimpleNamespace(chain_of_actuator=[0, 1, 2, 3])
    found = path_crossings(mechanism, analysis)
    assert [(c.case, c.position) for c in found] == [("P", 0.0), ("Q", pytest.approx(5.5))]


def test_singular_throughout_needs_every_defined_point_and_three_of_them():
    from benchmarks.mechanisms.singularities import SINGULAR_THROUGHOUT, singular_throughout

    noise = np.full(6, 1e-17)
    once = np.r_[1e-17, np.full(5, 0.3)]  # singular at one point only
    almost = np.r_[np.full(5, 1e-17), 10 * SINGULAR_THROUGHOUT]  # above the floor at one point
    gaps = np.r_[1e-17, np.nan, 1e-17, np.nan, 1e-17, np.nan]  # undefined where unreachable: judged where defined
    short = np.r_[1e-17, 1e-17, np.full(4, np.nan)]  # two defined points: too few to tell
    table = np.stack([noise, once, almost, gaps, short], axis=1)
    np.testing.assert_array_equal(singular_throughout(table), [True, False, False, True, False])
    from benchmarks.mechanisms.singularities import left_out_of_nearest

    np.testing.assert_array_equal(left_out_of_nearest(np.array([True, False])), [True, False])
    np.testing.assert_array_equal(left_out_of_nearest(np.array([True, True])), [False, False])  # all: Γ singular everywhere


def test_a_set_singular_at_every_point_is_not_the_nearest_static_singularity(rng):
    """A fourth cable from 1e-12 beside the third one's anchor: Γ has two rows equal to 1e-12, so the set of those two
    is singular at every point (its index about 1e-12), and the nearest static singularity is that of the other sets.
    Expected values: the other sets' indices, computed here from their 2 × 2 Γ_S directly."""
    robot = CableRobot4(anchors=((-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (0.5 - 1e-12, 0.5), (-0.5, 0.5)))
    points = rng.uniform(-0.3, 0.3, size=(40, 2))
    analysis = analyse_singularities(robot, robot.gamma(points))
    pairs = list(itertools.combinations(range(5), 2))
    duplicate = pairs.index((2, 3))
    np.testing.assert_array_equal(analysis.singular_throughout, np.arange(len(pairs)) == duplicate)
    gamma = robot.gamma(points).gamma
    others = [pair for pair in pairs if pair != (2, 3)]
    expected = np.min([_row_normalised_rcond_2x2(gamma[:, list(pair)]) for pair in others], axis=0)
    np.testing.assert_allclose(analysis.nearest_static, expected, rtol=1e-12)
    assert (analysis.nearest_static_set != duplicate).all()
    few = analyse_singularities(robot, robot.gamma(points[:2]))  # two points cannot tell: the set counts
    assert not few.singular_throughout.any() and (few.nearest_static <= 1e-11).all()


def _row_normalised_rcond_2x2(sub: np.ndarray) -> np.ndarray:
    unit = sub / np.linalg.norm(sub, axis=-1, keepdims=True)
    sigma = np.linalg.svd(unit, compute_uv=False)
    return sigma[:, -1] / sigma[:, 0]


def test_force_ellipsoid_axes_satisfy_eq11(rng):
    points = random_reachable_points(PAPER, rng, 5)
    kinematics = PAPER.gamma(points)
    analysis = analyse_singularities(PAPER, kinematics)
    from distributors.geometry.primary_sets import submatrices

    sub = submatrices(kinematics.gamma)
    for k in range(5):
        for s in range(6):
            for axis in range(2):
                w = analysis.ellipsoid_lengths[k, s, axis] * analysis.ellipsoid_directions[k, s, :, axis]
                inner = w @ np.linalg.solve(sub[k, s].T @ sub[k, s], w)
                assert inner == pytest.approx(1.0, rel=1e-9)
    np.testing.assert_allclose(analysis.mu, np.abs(np.linalg.det(sub)), rtol=1e-12)


def test_platform_gamma_by_finite_differences_and_roundtrip(rng):
    platform = PlanarPlatform3RRR.default()
    poses = rng.uniform([-0.1, -0.1, -0.3], [0.1, 0.1, 0.3], size=(20, 3))
    kinematics = platform.gamma(poses)
    assert kinematics.gamma.shape == (20, 6, 3) and kinematics.valid.all()
    np.testing.assert_allclose(platform.forward(kinematics.angles), np.repeat(poses[:, None], 3, axis=1), atol=1e-12)
    step = 1e-6
    actuated = [0, 1, 3, 4, 6, 7]
    for direction in range(3):
        offset = np.zeros(3)
        offset[direction] = step
        ahead = platform.inverse_kinematics(poses + offset)[0]
        behind = platform.inverse_kinematics(poses - offset)[0]
        derivative = (ahead - behind)[:, actuated] / (2 * step)
        np.testing.assert_allclose(kinematics.gamma[:, :, direction], derivative, rtol=1e-5, atol=1e-6)
    assert np.linalg.matrix_rank(kinematics.gamma[0]) == 3


def test_cable_robot_rows_are_unit_vectors_to_the_anchors():
    robot = CableRobot4()
    kinematics = robot.gamma([[0.0, 0.0], [0.2, -0.1], [0.7, 0.0]])
    root = 1 / np.sqrt(2)
    np.testing.assert_allclose(kinematics.gamma[0], [[-root, -root], [root, -root], [root, root], [-root, root]])
    np.testing.assert_allclose(np.linalg.norm(kinematics.gamma[1], axis=1), 1.0)
    assert kinematics.valid.tolist() == [True, True, False]
    assert np.isnan(kinematics.gamma[2]).all()


def test_unreachable_points_are_masked_not_raised():
    kinematics = PAPER.gamma([[5.0, 5.0], [0.5, 0.5], [np.nan, 0.0]])
    assert kinematics.reachable.tolist() == [False, True, False]
    assert np.isnan(kinematics.gamma[[0, 2]]).all()


def test_bad_geometry_and_shapes_raise_with_the_value():
    with pytest.raises(ValueError, match=r"-1\.0"):
        PlanarChain(base=(0, 0), link_lengths=(1.0, -1.0))
    with pytest.raises(ValueError, match=r"\[5\]"):
        HybridMechanism([PlanarChain(base=(0, 0), link_lengths=(1, 1), actuated=(0, 5))])
    with pytest.raises(ValueError, match=r"\(3, 3\)"):
        PAPER.gamma(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="min_tension"):
        CableRobot4(min_tension=0.0)


def test_analysis_rcond_is_eq10_whether_or_not_the_axes_are_kept(rng):
    from distributors.geometry.primary_sets import reciprocal_condition

    platform = PlanarPlatform3RRR.default()
    for mechanism, points in ((PAPER, random_reachable_points(PAPER, rng, 20)), (platform, rng.uniform(-0.1, 0.1, (20, 3)))):
        kinematics = mechanism.gamma(points)
        analysis = analyse_singularities(mechanism, kinematics)
        valid = kinematics.valid
        np.testing.assert_allclose(analysis.rcond[valid], reciprocal_condition(kinematics.gamma[valid]), rtol=1e-12, atol=1e-15)
        assert (analysis.ellipsoid_directions is None) == (mechanism.task_dim != 2)
