"""The single-instance fast paths of the primary-set closed forms at any d (distributors.kernels.paper.instance_sets and
the eq. (15) modes of mu_average_passes): the answers, info and statuses of ``distribute``, certified where they
can be and handed to ``distribute`` where round-off or a near-singular set could make the two differ."""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pytest
from hypothesis import given

import distributors
from distributors import Status
from distributors.prepared.call import FAST, GENERAL
from tests.conftest import well_conditioned
from tests.contract.test_fuzz_distributors import FUZZ_SETTINGS, hostile_problems
from tests.distributors.prepared.test_single_instance import assert_same

SET_METHODS = ["r", "mu-adjugate", "eq15-as-printed", "switch-mu", "switch-r", "master-slave"]


def _assert_same_info(answer, reference) -> None:
    """The same info keys as ``distribute``, each of the same type and value."""
    assert set(answer.info) == set(reference.info)
    for key, value in reference.info.items():
        expected = value[()] if isinstance(value, np.ndarray) and value.ndim == 0 else value
        if isinstance(expected, list):
            assert answer.info[key] == expected
            continue
        assert np.asarray(answer.info[key]).dtype == np.asarray(expected).dtype, key
        np.testing.assert_allclose(answer.info[key], expected, rtol=1e-9, atol=0, err_msg=key)


@pytest.mark.parametrize("name", SET_METHODS)
@pytest.mark.parametrize("shape", [(6, 3), (9, 6), (12, 6), (5, 1)])
def test_regular_instances_are_answered_by_the_fast_path_as_distribute_answers_them(name, shape, rng):
    method = distributors.get(name)
    call = method.prepare(*shape, -2.0, 2.0)
    assert call.has_fast_path
    gammas, wrenches = well_conditioned(rng, 4, *shape)
    fast = 0
    for gamma, wrench in zip(gammas, wrenches):
        answer, reference = call(gamma, wrench), method.distribute(gamma, wrench, -2.0, 2.0)
        assert_same(answer, reference, method.capabilities)
        _assert_same_info(answer, reference)
        fast += answer.answered_by == FAST
    # d = 1: every r_S is 1, a tie each time; eq. 15 as printed leaves its unbalanced answers to distribute
    if not (name == "switch-r" and shape[1] == 1) and method.capabilities.balances_wrench:
        assert fast == len(gammas)


@pytest.mark.parametrize("name", SET_METHODS)
def test_bad_numbers_and_a_rank_deficient_gamma_are_left_to_distribute(name):
    method = distributors.get(name)
    call = method.prepare(6, 3)
    gamma = np.random.default_rng(5).normal(size=(6, 3))
    wrench = np.array([1.0, -2.0, 0.5])
    for broken, status in (
        (np.where(np.eye(6, 3, dtype=bool), np.nan, gamma), Status.INVALID),
        (np.outer(np.arange(1.0, 7.0), [1.0, 2.0, 3.0]), None),
    ):
        answer = call(broken, wrench)
        assert answer.answered_by == GENERAL
        reference = method.distribute(broken, wrench)
        assert_same(answer, reference, method.capabilities)
        assert status is None or answer.status == status


def test_the_switching_scores_are_the_sets_determinants_and_singular_values(rng):
    """The chosen set is the argmax of μ_S = |det Γ_S| (of r_S = σ_min/σ_max), computed here by numpy per set, and
    ``chosen_score`` is its value on Γ's own scale."""
    gammas, wrenches = well_conditioned(rng, 5, 8, 4)
    sets = list(combinations(range(8), 4))
    for gamma, wrench in zip(gammas, wrenches):
        dets = np.array([abs(np.linalg.det(gamma[list(s)] * 1000.0)) for s in sets])
        sigma = [np.linalg.svd(gamma[list(s)], compute_uv=False) for s in sets]
        rconds = np.array([s[-1] / s[0] for s in sigma])
        for name, scores, scale in (("switch-mu", dets, 1000.0), ("switch-r", rconds, 1.0)):
            answer = distributors.get(name).prepare(8, 4)(gamma * scale, wrench)
            assert answer.answered_by == FAST
            best = int(np.argmax(scores))
            assert answer.info["chosen_set"] == best
            assert answer.info["chosen_score"] == pytest.approx(scores[best], rel=1e-12)
            members = list(sets[best])
            expected = np.zeros(8)
            expected[members] = np.linalg.solve((gamma[members] * scale).T, wrench)
            np.testing.assert_allclose(answer.torques, expected, rtol=0, atol=1e-12 * np.abs(expected).max())


@pytest.mark.parametrize("name", ["switch-mu", "switch-r"])
def test_a_tie_between_the_best_sets_is_decided_by_distribute(name):
    """Rows e₁, e₂, e₃, −e₃: sets {1,2,3} and {1,2,4} have μ = r = 1 exactly, the others are singular. Which is
    chosen is distribute's choice (the first). Shrinking row 3 by 1e-6 makes set {1,2,4} the clear best (μ and r of
    {1,2,3} become 1 − 1e-6), which the fast path then chooses itself."""
    method = distributors.get(name)
    call = method.prepare(4, 3)
    gamma = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])
    wrench = np.array([0.5, -1.0, 2.0])
    answer = call(gamma, wrench)
    assert answer.answered_by == GENERAL
    assert answer.info["chosen_set"] == 0
    np.testing.assert_allclose(answer.torques, [0.5, -1.0, 2.0, 0.0])
    gamma[2, 2] = 1.0 - 1e-6
    answer = call(gamma, wrench)
    reference = method.distribute(gamma, wrench)
    assert answer.answered_by == FAST
    assert answer.info["chosen_set"] == int(reference.info["chosen_set"]) == 1
    np.testing.assert_allclose(answer.torques, [0.5, -1.0, 0.0, -2.0])
    assert_same(answer, reference, method.capabilities)


def test_master_slave_answers_only_a_set_it_certifies_and_leaves_singular_ones_to_distribute():
    """Set {1,2,3} with σ_min/σ_max = 1e-11 (above the set threshold 1e-12: OK by distribute, but not certified),
    1e-13 (below it: SINGULAR, though above d·eps) and 1e-17 (SINGULAR)."""
    method = distributors.get("master-slave")
    call = method.prepare(4, 3)
    rotation = np.linalg.qr(np.random.default_rng(2).normal(size=(3, 3)))[0]
    wrench = np.array([1.0, 0.5, -0.25])
    for smallest, status in ((1e-1, Status.OK), (1e-11, Status.OK), (1e-13, Status.SINGULAR), (1e-17, Status.SINGULAR)):
        gamma = np.vstack((rotation @ np.diag([1.0, 0.7, smallest]), [[1.0, 1.0, 1.0]]))
        answer = call(gamma, wrench)
        assert answer.status == status
        assert answer.answered_by == (FAST if smallest == 1e-1 else GENERAL)
        assert_same(answer, method.distribute(gamma, wrench), method.capabilities)


def test_a_near_singular_set_is_left_to_distribute_by_the_r_average():
    """Rows e₁, e₂, e₃ and e₃ + 1e-10·(e₁ + e₂): the sets holding rows 3 and 4 have r_S ≈ 1e-10 < set_rcond, a term
    distribute takes in limit form; with row 4 at (0.3, 0.4, 1) every set is regular."""
    method = distributors.get("r")
    call = method.prepare(4, 3)
    gamma = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1e-10, 1e-10, 1.0]])
    wrench = np.array([0.5, -1.0, 2.0])
    answer = call(gamma, wrench)
    assert answer.answered_by == GENERAL
    reference = method.distribute(gamma, wrench)
    assert_same(answer, reference, method.capabilities)
    _assert_same_info(answer, reference)
    gamma[3] = [0.3, 0.4, 1.0]
    assert call(gamma, wrench).answered_by == FAST


CLOSED_ANY_D = ["mu", "mu2", "min-norm", *SET_METHODS]


@pytest.mark.parametrize("name", CLOSED_ANY_D)
@FUZZ_SETTINGS
@given(problem=hostile_problems())
def test_hostile_numbers_give_the_status_and_answer_of_distribute(name, problem):
    """Zeros, subnormals, the ends of the float range, NaN, repeated rows: per instance, the prepared call's status is
    distribute's, and so is τ where it is OK (on whichever path answered)."""
    gamma, wrench, lower, upper = problem
    method = distributors.get(name)
    shape = gamma.shape[1:]
    try:
        call = method.prepare(*shape, lower, upper)
    except distributors.InvalidProblemError:
        return  # limits of the wrong shape for prepare (a batch of them): distribute's usage error
    with np.errstate(all="ignore"):
        for instance in range(gamma.shape[0]):
            answer = call(gamma[instance], wrench[instance])
            reference = method.distribute(gamma[instance], wrench[instance], lower, upper)
            assert answer.status == Status(int(reference.status)), (answer.answered_by, answer.messages, str(reference.messages))
            if answer.ok:
                scale = max(1.0, float(np.abs(reference.torques).max()))
                np.testing.assert_allclose(answer.torques, reference.torques, rtol=1e-8, atol=1e-8 * scale)


def test_master_slave_calls_a_structurally_singular_set_singular_on_the_trifinger_grid():
    """The first 6 actuators of the TriFinger grasp are singular by structure (r_S of 1e-15 or so after unit scaling,
    which d·eps let through at some points with 3e13 N·m): every OK answer's set has r_S > 1e-12, recomputed here by
    an SVD of Γ_S, and every instance below it is SINGULAR."""
    from benchmarks.run.prepare import prepare_case
    from benchmarks.suite.cases import get_case

    prepared = prepare_case(get_case("trifinger-cube-grid"))
    gamma = prepared.kinematics.gamma
    result = distributors.get("master-slave").distribute(gamma, prepared.case.wrench(0, kinematics=prepared.kinematics))
    valid = prepared.kinematics.valid
    sigma = np.linalg.svd(np.nan_to_num(gamma[:, :6, :]), compute_uv=False)
    ratio = sigma[:, -1] / sigma[:, 0]
    assert (ratio[result.ok] > 1e-12).all()
    assert (result.status[valid & (ratio <= 1e-12)] == Status.SINGULAR).all()
    # the first 6 actuators are two fingers: two point contacts cannot resist a moment about the line through them,
    # so this set is singular everywhere, and rounding alone had let some points through as OK
    assert (ratio[valid] <= 1e-12).all()
    assert not result.ok.any()
