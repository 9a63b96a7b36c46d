"""Rank-deficient Γ with w in the range of Γᵀ: min-norm, the QPs and the LP solve it; the rest stays SINGULAR."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

import distributors
from distributors import Status

SOLVERS = ["min-norm", "qp", "qp-daqp", "qp-batched", "qp-cvxpy", "min-max"]


def rank_deficient(rng, count, n_actuators, task_dim, rank):
    left = rng.normal(size=(count, n_actuators, rank))
    right = rng.normal(size=(count, task_dim, rank))
    gamma = np.einsum("nrk,ndk->nrd", left, right)
    wrench = np.einsum("nrd,nr->nd", gamma, rng.uniform(-1, 1, size=(count, n_actuators)))  # in the range of Γᵀ
    return gamma, wrench


@pytest.mark.parametrize("shape", [(4, 2, 1), (6, 3, 2), (6, 3, 1), (8, 6, 4)])
def test_min_norm_is_the_pseudo_inverse_answer(rng, shape):
    gamma, wrench = rank_deficient(rng, 12, *shape)
    result = distributors.get("min-norm").distribute(gamma, wrench)
    assert result.ok.all()
    expected = np.einsum("nrd,nd->nr", np.linalg.pinv(np.swapaxes(gamma, 1, 2)), wrench)
    np.testing.assert_allclose(result.torques, expected, rtol=1e-9, atol=1e-10)


def test_the_limits_qp_agrees_across_solvers_and_keeps_the_limits(rng):
    gamma, wrench = rank_deficient(rng, 15, 6, 3, 2)
    answers = {}
    for name in ("qp", "qp-daqp", "qp-batched", "qp-cvxpy"):
        result = distributors.get(name).distribute(gamma, wrench, -0.9, 0.9)
        ok = result.ok
        assert ok.sum() >= 10, name
        assert (np.abs(result.torques[ok]) <= 0.9 + 1e-7).all()
        np.testing.assert_allclose(np.einsum("nrd,nr->nd", gamma[ok], result.torques[ok]), wrench[ok], atol=1e-7)
        answers[name] = result
    both = answers["qp"].ok & answers["qp-cvxpy"].ok
    np.testing.assert_allclose(answers["qp"].torques[both], answers["qp-cvxpy"].torques[both], atol=1e-5)


def test_min_max_against_a_fresh_lp_on_the_redundant_equations(rng):
    gamma, wrench = rank_deficient(rng, 10, 6, 3, 2)
    result = distributors.get("min-max").distribute(gamma, wrench)
    assert result.ok.all()
    for k in range(10):
        r = gamma.shape[1]
        cost = np.r_[np.zeros(r), 1.0]
        bound_rows = np.block([[np.eye(r), -np.ones((r, 1))], [-np.eye(r), -np.ones((r, 1))]])
        equality = np.c_[gamma[k].T, np.zeros(3)]
        lp = linprog(cost, A_ub=bound_rows, b_ub=np.zeros(2 * r), A_eq=equality, b_eq=wrench[k], bounds=[(None, None)] * (r + 1))
        assert lp.status == 0
        assert np.abs(result.torques[k]).max() == pytest.approx(lp.fun, rel=1e-7, abs=1e-9)


def test_a_load_outside_the_range_stays_singular_and_closed_forms_stay_singular(rng):
    gamma, wrench = rank_deficient(rng, 6, 4, 2, 1)
    pushed = wrench + np.einsum("ndk->nd", np.linalg.svd(gamma)[2][:, 1:, :].transpose(0, 2, 1))  # add a part outside
    for name in SOLVERS:
        result = distributors.get(name).distribute(gamma, pushed)
        assert (result.status == Status.SINGULAR).all(), name
        assert "outside the range" in result.messages[0]
    for name in ("mu", "mu2", "r", "switch-mu"):
        assert (distributors.get(name).distribute(gamma, wrench).status == Status.SINGULAR).all(), name


def test_a_frictionless_grasp_under_gravity():
    """Two vertical fingers under a block, d = 3 (fx, fy, moment): Γ has rank 2, and gravity lies in its range."""
    gamma = np.array([[[0.0, 1.0, -0.5], [0.0, 1.0, 0.5]]]).repeat(1, axis=0)
    gamma = np.concatenate([gamma, gamma * 0.5], axis=1)  # four actuators, two per finger
    wrench = np.array([[0.0, 2.0, 0.0]])  # hold up a weight of 2, no moment
    for name in SOLVERS:
        result = distributors.get(name).distribute(gamma, wrench, 0.0, 5.0)
        assert result.ok.all(), (name, result.messages)
        np.testing.assert_allclose(np.einsum("nrd,nr->nd", gamma, result.torques), wrench, atol=1e-7)
