"""Prepared calls with each instance's own friction cones: ``solve(gamma, wrench, cones)``.

The problems are a three-finger point-contact grasp of a cube, written out here: finger k presses with
f_k = τ[3k : 3k + 3] at p_k on a face, so A_k selects its three torques and Γᵀτ = Σ_k (f_k, p_k × f_k) (a grasp map,
Murray, Li and Sastry, *A Mathematical Introduction to Robotic Manipulation*, 1994, ch. 5). The contact points move
and turn from call to call, as they do along a grasp's path.
"""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from distributors import InvalidProblemError, Status
from distributors.geometry.cones import FrictionCones
from distributors.prepared.call import FAST, GENERAL

WEIGHT = np.array([0.0, 0.0, 0.94, 0.0, 0.0, 0.0])
"""What the fingers supply to hold a 96 g cube against gravity: +m g upwards (N), no moment."""


def skew(p: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def grasp(angle: float, fingers: tuple[int, ...] = (0, 1, 2), friction=1.0, min_normal=0.05, offset: float = 0.0):
    """Γ (9, 6) and the cones of fingers on the cube's side faces at 0°, 120°, 240° (+ ``angle``), 3 cm from its centre.

    Fingers not in ``fingers`` are lifted: their columns of Γ stay (their torques move nothing) and they have no
    cone; ``offset`` adds a constant force b_k (a chain's weight at its contact) along −z.
    """
    gamma = np.zeros((9, 6))
    maps, normals = [], []
    for k in range(3):
        heading = angle + 2 * np.pi * k / 3
        outward = np.array([np.cos(heading), np.sin(heading), 0.0])
        point = 0.03 * outward + np.array([0.0, 0.0, 0.005 * np.sin(3 * angle)])
        block = np.zeros((3, 9))
        block[:, 3 * k : 3 * k + 3] = np.eye(3)
        if k in fingers:
            gamma[3 * k : 3 * k + 3] = np.hstack([np.eye(3), skew(point).T])  # τ_kᵀ(f, p × f) = f·(…): Γᵀτ = Σ (f, p × f)
            maps.append(block)
            normals.append(-outward)
    offsets = np.tile([0.0, 0.0, -offset], (len(maps), 1)) if offset else None
    cones = FrictionCones(
        np.array(maps)[None], np.array(normals)[None], friction, min_normal, None if offsets is None else offsets[None]
    )
    return gamma, cones


def independent_checks(gamma, wrench, torques, cones, limit):
    """Equilibrium, limits and the exact cones of τ, computed here from the forces."""
    assert np.abs(gamma.T @ torques - wrench).max() <= 1e-7 * (1 + np.abs(wrench).max())
    assert np.abs(torques).max() <= limit * (1 + 1e-7)
    offsets = cones.offset_rows(0)
    for k in range(cones.count):
        force = cones.force_maps[0, k] @ torques + offsets[k]
        normal = force @ cones.normals[0, k]
        tangential = np.linalg.norm(force - normal * cones.normals[0, k])
        assert normal >= cones.min_normal[k] - 1e-6
        assert tangential <= cones.friction[k] * normal + 1e-6


ANGLES = np.linspace(0.0, 0.6, 25)


@pytest.mark.parametrize("name", ["socp", "qp-cones"])
def test_per_call_cones_match_distribute_along_a_path(name):
    method = distributors.get(name)
    call = method.prepare(9, 6, -2.0, 2.0)
    tolerance = 1e-6 if name == "socp" else 1e-9  # an interior point's answer, to its gap; an active set's, exact
    for angle in ANGLES:
        gamma, cones = grasp(angle)
        answer = call(gamma, WEIGHT, cones)
        reference = method.distribute(gamma, WEIGHT, -2.0, 2.0, cones=cones)
        assert answer.answered_by == FAST
        assert answer.status == Status.OK == int(reference.status)
        np.testing.assert_allclose(answer.torques, reference.torques, atol=tolerance * np.abs(reference.torques).max())
        independent_checks(gamma, WEIGHT, answer.torques, cones, 2.0)
        assert answer.cone_violation == pytest.approx(float(reference.cone_violation), abs=1e-9)


@pytest.mark.parametrize("name", ["socp", "qp-cones"])
def test_a_contact_layout_change_and_new_friction_are_followed(name):
    """Lifting a finger changes the contact count; a new μ or f_min changes the cones: each call follows its own."""
    method = distributors.get(name)
    call = method.prepare(9, 6, -5.0, 5.0)
    for fingers, friction, least in (((0, 1, 2), 1.0, 0.05), ((0, 1), 1.2, 0.05), ((0, 1, 2), 0.6, 0.3), ((1, 2), 1.5, 0.0)):
        gamma, cones = grasp(0.2, fingers, friction, least)
        answer = call(gamma, WEIGHT, cones)
        reference = method.distribute(gamma, WEIGHT, -5.0, 5.0, cones=cones)
        assert answer.status == Status(int(reference.status)), (fingers, answer.messages, reference.messages)
        if answer.status == Status.OK:
            np.testing.assert_allclose(answer.torques, reference.torques, atol=1e-6 * np.abs(reference.torques).max())
            independent_checks(gamma, WEIGHT, answer.torques, cones, 5.0)


def test_offsets_are_part_of_the_cones():
    """A chain's weight at its contact (b_k) changes the answer; the fast path gives distribute's."""
    method = distributors.get("socp")
    call = method.prepare(9, 6, -2.0, 2.0)
    gamma, cones = grasp(0.1, offset=0.2)
    answer = call(gamma, WEIGHT, cones)
    reference = method.distribute(gamma, WEIGHT, -2.0, 2.0, cones=cones)
    assert answer.answered_by == FAST and answer.ok
    np.testing.assert_allclose(answer.torques, reference.torques, atol=1e-6)
    independent_checks(gamma, WEIGHT, answer.torques, cones, 2.0)
    unweighted = call(*grasp(0.1)[:1], WEIGHT, grasp(0.1)[1])
    assert np.abs(unweighted.torques - answer.torques).max() > 1e-3


def test_an_infeasible_instance_is_certified_by_the_one_solve():
    """Limits too small for the weight with μ = 0.3: INFEASIBLE from the fast path, with a certificate that proves it
    on the data as given, and the verdict of an independent cvxpy SOCP."""
    import cvxpy as cp

    from distributors.methods.contact.socp import certificate_checks, conic_data

    method = distributors.get("socp")
    limit = 0.5
    call = method.prepare(9, 6, -limit, limit)
    gamma, cones = grasp(0.1, friction=0.3)
    answer = call(gamma, WEIGHT * 3, cones)
    reference = method.distribute(gamma, WEIGHT * 3, -limit, limit, cones=cones)
    assert answer.status == Status.INFEASIBLE == int(reference.status)
    assert answer.answered_by == FAST and answer.messages == str(reference.messages[()])
    bounds = np.full((1, 9), limit)
    matrix, right, kinds = conic_data(gamma[None], WEIGHT[None] * 3, -bounds, bounds, cones, 0)
    assert certificate_checks(matrix, right, kinds, answer.info["certificate"])
    tau = cp.Variable(9)
    constraints = [gamma.T @ tau == WEIGHT * 3, cp.abs(tau) <= limit]
    for k in range(3):
        force, normal = cones.force_maps[0, k] @ tau, cones.normals[0, k]
        constraints += [normal @ force >= cones.min_normal[k], cp.norm(force - normal * (normal @ force)) <= 0.3 * (normal @ force)]
    problem = cp.Problem(cp.Minimize(cp.sum_squares(tau)), constraints)
    problem.solve(solver="CLARABEL")
    assert problem.status == "infeasible"


def test_cones_given_to_prepare_apply_when_a_call_gives_none():
    method = distributors.get("socp")
    gamma, cones = grasp(0.3)
    call = method.prepare(9, 6, -2.0, 2.0, cones=cones)
    assert call.has_fast_path
    answer = call(gamma, WEIGHT)
    assert answer.ok and answer.answered_by == FAST
    independent_checks(gamma, WEIGHT, answer.torques, cones, 2.0)


def test_non_finite_cone_data_is_an_invalid_instance_as_in_distribute():
    method = distributors.get("qp-cones")
    call = method.prepare(9, 6, -2.0, 2.0)
    gamma, cones = grasp(0.0)
    maps = cones.force_maps.copy()
    maps[0, 1, 0, 3] = np.nan
    broken = FrictionCones(maps, cones.normals, cones.friction, cones.min_normal)
    answer = call(gamma, WEIGHT, broken)
    reference = method.distribute(gamma, WEIGHT, -2.0, 2.0, cones=broken)
    assert answer.answered_by == GENERAL
    assert answer.status == Status(int(reference.status)) == Status.INVALID


def test_bad_cones_name_what_is_wrong():
    call = distributors.get("socp").prepare(9, 6, -2.0, 2.0)
    gamma, cones = grasp(0.0)
    with pytest.raises(InvalidProblemError, match="FrictionCones"):
        call(gamma, WEIGHT, {"force_maps": cones.force_maps})
    with pytest.raises(InvalidProblemError, match="one instance with r = 9"):
        call(gamma, WEIGHT, cones.broadcast(2))
    other = FrictionCones(np.zeros((1, 3, 3, 8)), cones.normals, 1.0)
    with pytest.raises(InvalidProblemError, match=r"r = 9.*\(1, 3, 3, 8\)"):
        call(gamma, WEIGHT, other)


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_a_backend_without_a_direct_model_keeps_distribute():
    method = distributors.get("qp-cones(solver=clarabel)")
    call = method.prepare(9, 6, -2.0, 2.0)
    gamma, cones = grasp(0.0)
    answer = call(gamma, WEIGHT, cones)
    assert answer.answered_by == GENERAL and answer.ok


def test_min_max_cones_gives_distributes_peak_on_its_warm_model():
    """The peak is unique where τ may not be: the prepared peak equals distribute's and an independent LP's (scipy,
    the same pyramids), and its τ balances the load within the limits and the exact cones."""
    from scipy.optimize import linprog

    from distributors.geometry.cones import pyramid_rows

    method = distributors.get("min-max-cones")
    call = method.prepare(9, 6, -2.0, 2.0)
    for angle in ANGLES[::4]:
        gamma, cones = grasp(angle)
        answer = call(gamma, WEIGHT, cones)
        reference = method.distribute(gamma, WEIGHT, -2.0, 2.0, cones=cones)
        assert answer.answered_by == FAST and answer.ok
        assert answer.info["peak"] == pytest.approx(float(reference.info["peak"]), rel=1e-7)
        rows, right = pyramid_rows(cones)
        eye, ones = np.eye(9), np.ones((9, 1))
        inequality = np.vstack(
            [np.hstack([eye, -ones]), np.hstack([-eye, -ones]), np.hstack([rows[0], np.zeros((len(rows[0]), 1))])]
        )
        bound = np.r_[np.zeros(18), right[0]]
        lp = linprog(np.r_[np.zeros(9), 1.0], A_ub=inequality, b_ub=bound, A_eq=np.hstack([gamma.T, np.zeros((6, 1))]),
                     b_eq=WEIGHT, bounds=[(-2.0, 2.0)] * 9 + [(0, None)])  # fmt: skip
        assert answer.info["peak"] == pytest.approx(lp.fun, rel=1e-7)
        independent_checks(gamma, WEIGHT, answer.torques, cones, 2.0)


@pytest.mark.parametrize("name", ["mu", "min-norm", "qp-daqp"])
def test_a_method_that_does_not_honour_cones_keeps_its_fast_path_and_reports_the_violation(name):
    """The cones never change such a method's τ or status; the call measures their violation as distribute does."""
    method = distributors.get(name)
    call = method.prepare(9, 6, -2.0, 2.0)
    for angle in ANGLES[::6]:
        gamma, cones = grasp(angle, friction=0.2)  # a low μ: some answers leave the cones
        answer = call(gamma, WEIGHT, cones)
        reference = method.distribute(gamma, WEIGHT, -2.0, 2.0, cones=cones)
        assert answer.answered_by == FAST and answer.status == Status(int(reference.status))
        np.testing.assert_allclose(answer.torques, reference.torques, atol=1e-9)
        assert answer.cone_violation == pytest.approx(float(reference.cone_violation), abs=1e-12)
        offsets = cones.offset_rows(0)
        worst = 0.0  # the violation recomputed here from the forces
        for k in range(cones.count):
            force = cones.force_maps[0, k] @ answer.torques + offsets[k]
            normal = force @ cones.normals[0, k]
            tangential = np.linalg.norm(force - normal * cones.normals[0, k])
            worst = max(worst, tangential - cones.friction[k] * normal, cones.min_normal[k] - normal)
        assert answer.cone_violation == pytest.approx(max(worst, 0.0), abs=1e-12)


def bounded(cones: FrictionCones, least, most) -> FrictionCones:
    """``cones`` with this instance's own least and largest normal forces, (1, K) each (as a contact schedule gives)."""
    return FrictionCones(
        cones.force_maps, cones.normals, cones.friction, np.atleast_2d(least), cones.offsets, max_normal=np.atleast_2d(most)
    )


def normal_forces(cones: FrictionCones, torques: np.ndarray) -> np.ndarray:
    offsets = cones.offset_rows(0)
    return np.array([(cones.force_maps[0, k] @ torques + offsets[k]) @ cones.normals[0, k] for k in range(cones.count)])


@pytest.mark.parametrize("name", ["socp", "qp-cones", "min-max-cones"])
def test_normal_force_bounds_too_small_to_hold_the_cube_are_distributes_verdict(name):
    """f_max = 0.1 N on every finger with μ = 1: friction holds at most 0.3 N of the 0.94 N weight. The fast path does
    not certify it (a ceiling row is not one of the instance's own data where it is always met); distribute does."""
    method = distributors.get(name)
    call = method.prepare(9, 6, -2.0, 2.0)
    gamma, cones = grasp(0.2)
    scheduled = bounded(cones, [0.05] * 3, [0.1] * 3)
    answer = call(gamma, WEIGHT, scheduled)
    reference = method.distribute(gamma, WEIGHT, -2.0, 2.0, cones=scheduled)
    assert answer.answered_by == GENERAL
    assert answer.status == Status(int(reference.status)) == Status.INFEASIBLE


def test_a_call_without_bounds_after_one_with_them_is_unbounded_again():
    """The kept warm model forgets the last call's ceilings (qp-cones keeps them as the floor rows' lower bounds)."""
    method = distributors.get("qp-cones")
    call = method.prepare(9, 6, -2.0, 2.0)
    gamma, cones = grasp(0.1)
    free = call(gamma, WEIGHT, cones)
    pressed = normal_forces(cones, free.torques)
    call(gamma, WEIGHT, bounded(cones, [0.05] * 3, 0.8 * pressed))
    again = call(gamma, WEIGHT, cones)
    assert again.answered_by == FAST
    np.testing.assert_allclose(again.torques, free.torques, atol=1e-12)
