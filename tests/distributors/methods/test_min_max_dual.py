"""The d = 2 dual path of ``min-max`` against HiGHS, hand solutions and its own certificate."""

from __future__ import annotations

import numpy as np
import pytest

import distributors
import distributors.methods.baselines.min_max as min_max_module
from distributors import Status

DUAL = "dual d = 2 (certified)"


def fresh_highs(gamma, wrench, lower=None, upper=None):
    """The same LP, a fresh HiGHS dual simplex per instance, no dual path."""
    return distributors.get("min-max", method="highs-ds", dual_d2=False).distribute(gamma, wrench, lower, upper)


@pytest.mark.parametrize("n_actuators", [3, 4, 6, 9])
def test_dual_path_agrees_with_fresh_highs(n_actuators, rng):
    gamma, wrench = rng.normal(size=(400, n_actuators, 2)), rng.normal(size=(400, 2))
    fast = distributors.get("min-max").distribute(gamma, wrench)
    reference = fresh_highs(gamma, wrench)
    used = fast.solver.solver_status == DUAL
    assert used.mean() > 0.99  # the path is taken, not just its fallback
    assert (fast.status == Status.OK).all() and (reference.status == Status.OK).all()
    np.testing.assert_allclose(fast.info["peak"], reference.info["peak"], rtol=1e-9)
    # with random data the dual optimum is unique, hence so is τ (complementary slackness fixes all but one, eq. 7 the rest)
    np.testing.assert_allclose(fast.torques, reference.torques, rtol=0, atol=1e-8 * np.abs(reference.torques).max())


def test_hand_solution_three_actuators():
    # τ = u12 + α(1, 1, −1); max(|1 + α|, |2 + α|, |α|) is least at α = −1: τ = (0, 1, 1), peak 1, and unique
    result = distributors.get("min-max").distribute(np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]), np.array([1.0, 2.0]))
    assert result.solver.solver_status == DUAL
    np.testing.assert_allclose(result.torques, [0.0, 1.0, 1.0], atol=1e-15)


def test_zero_wrench_needs_no_torque():
    result = distributors.get("min-max").distribute(np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]), np.zeros(2))
    assert result.status == Status.OK and result.solver.solver_status == DUAL
    np.testing.assert_array_equal(result.torques, np.zeros(3))


def test_a_tie_at_the_median_goes_to_highs():
    # two opposed pairs: τ1 − τ2 = 1, τ3 − τ4 = 1, peak ½ on a face of minimisers; the dual has ties
    gamma = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    result = distributors.get("min-max").distribute(gamma, np.array([1.0, 1.0]))
    assert result.status == Status.OK and result.solver.solver_status != DUAL
    assert result.info["peak"] == pytest.approx(0.5, abs=1e-12)


LIMITS = {
    "symmetric": (lambda rng, n, r: (-np.ones((n, r)), np.ones((n, r)))),
    "cable": (lambda rng, n, r: (np.full((n, r), 0.1), np.full((n, r), 10.0))),
    "one-sided": (lambda rng, n, r: (np.full((n, r), -np.inf), rng.uniform(0.2, 2.0, size=(n, r)))),
    "mixed": (
        lambda rng, n, r: (
            np.where(rng.random((n, r)) < 0.5, -np.inf, -rng.uniform(0.1, 2.0, (n, r))),
            np.where(rng.random((n, r)) < 0.5, np.inf, rng.uniform(0.1, 2.0, (n, r))),
        )
    ),
}


@pytest.mark.parametrize("kind", list(LIMITS))
@pytest.mark.parametrize("n_actuators", [3, 4, 6])
def test_limits_path_agrees_with_fresh_highs(kind, n_actuators, rng):
    gamma, wrench = rng.normal(size=(300, n_actuators, 2)), rng.normal(size=(300, 2))
    lower, upper = LIMITS[kind](rng, 300, n_actuators)
    fast = distributors.get("min-max").distribute(gamma, wrench, lower, upper)
    reference = fresh_highs(gamma, wrench, lower, upper)
    np.testing.assert_array_equal(fast.status, reference.status)  # infeasible ones too
    ok = reference.status == Status.OK
    assert ok.sum() > 30
    np.testing.assert_allclose(fast.info["peak"][ok], reference.info["peak"][ok], rtol=1e-9)
    assert (fast.limit_violation[ok] <= 1e-9 * np.nanmax(np.abs(np.r_[lower[np.isfinite(lower)], upper[np.isfinite(upper)]]))).all()
    assert (fast.solver.solver_status[ok] == DUAL).mean() > 0.8  # the path is taken


def test_hand_solutions_with_limits():
    # τ = (1 + α, 2 + α, −α) balances w = (1, 2); τ3 ≤ 0.5 means α ≥ −0.5, and then
    # max(|1 + α|, |2 + α|, |α|) = 2 + α is least at α = −0.5: τ = (0.5, 1.5, 0.5), peak 1.5
    gamma, wrench = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]), np.array([1.0, 2.0])
    result = distributors.get("min-max").distribute(gamma, wrench, [-5.0, -5.0, -5.0], [5.0, 5.0, 0.5])
    assert result.solver.solver_status == DUAL
    np.testing.assert_allclose(result.torques, [0.5, 1.5, 0.5], atol=1e-14)
    # |τ| ≤ 0.9 asks α ∈ [−1.9, −0.1] ∩ [−2.9, −1.1] ∩ [−0.9, 0.9] = ∅
    assert distributors.get("min-max").distribute(gamma, wrench, -0.9, 0.9).status == Status.INFEASIBLE


def test_a_mixed_batch_is_merged_in_place(rng):
    gamma, wrench = rng.normal(size=(60, 4, 2)), rng.normal(size=(60, 2))
    upper = np.full((60, 4), np.inf)
    upper[::3] = 0.9  # every third instance has limits
    gamma[5, 0, 0] = np.nan  # invalid
    gamma[7] = np.outer(np.arange(1.0, 5.0), [1.0, 2.0])  # rank 1
    gamma[9] = [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]  # a tie: HiGHS
    result = distributors.get("min-max").distribute(gamma, wrench, -upper, upper)
    assert result.status[5] == Status.INVALID and result.status[7] == Status.SINGULAR
    assert result.solver.solver_status[9] != DUAL
    for k in range(60):
        one = fresh_highs(gamma[k], wrench[k], -upper[k], upper[k])
        assert result.status[k] == one.status, k
        if one.status == Status.OK:
            assert result.info["peak"][k] == pytest.approx(float(one.info["peak"]), rel=1e-9)
            assert result.limit_violation[k] <= 1e-9


def test_an_answer_that_misses_its_bound_is_not_accepted(monkeypatch, rng):
    gamma, wrench = rng.normal(size=(50, 4, 2)), rng.normal(size=(50, 2))
    real = min_max_module.min_peak_d2

    def lying(gamma, wrench):
        torques, bound, settled = real(gamma, wrench)
        # the minimum-norm τ balances w but its peak is above the optimum, hence above the bound
        normal = np.einsum("nrd,nre->nde", gamma, gamma)
        min_norm = np.einsum("nrd,nd->nr", gamma, np.linalg.solve(normal, wrench[..., None])[..., 0])
        return min_norm, bound, settled

    monkeypatch.setattr(min_max_module, "min_peak_d2", lying)
    result = distributors.get("min-max").distribute(gamma, wrench)
    reference = fresh_highs(gamma, wrench)
    np.testing.assert_allclose(result.info["peak"], reference.info["peak"], rtol=1e-9)
    # minimum norm and minimum peak coincide only by accident: almost all went to HiGHS
    assert (result.solver.solver_status == DUAL).mean() < 0.1


@pytest.mark.parametrize("gamma_scale, wrench_scale", [(1e-6, 1e6), (1e5, 1e-7), (1.0, 1e-300)])
def test_scaling(gamma_scale, wrench_scale, rng):
    gamma, wrench = rng.normal(size=(100, 5, 2)), rng.normal(size=(100, 2))
    base = distributors.get("min-max").distribute(gamma, wrench)
    scaled = distributors.get("min-max").distribute(gamma * gamma_scale, wrench * wrench_scale)
    assert (scaled.status == Status.OK).all()
    np.testing.assert_allclose(scaled.info["peak"], base.info["peak"] * wrench_scale / gamma_scale, rtol=1e-9)


def test_dual_d2_must_be_a_bool():
    with pytest.raises(ValueError, match="dual_d2"):
        distributors.get("min-max", dual_d2="yes")


def test_infeasible_limits_are_certified_before_highs(rng):
    """d = 2 with tight limits: every instance a Farkas certificate settles never reaches HiGHS, and the verdicts are
    those of an independent feasibility LP."""
    from scipy.optimize import linprog

    gamma, wrench = rng.normal(size=(60, 4, 2)), 3 * rng.normal(size=(60, 2))
    result = distributors.get("min-max").distribute(gamma, wrench, -0.5, 0.5)
    for k in range(60):
        feasible = linprog(np.zeros(4), A_eq=gamma[k].T, b_eq=wrench[k], bounds=[(-0.5, 0.5)] * 4, method="highs").status == 0
        assert (result.status[k] == distributors.Status.INFEASIBLE) == (not feasible)
    infeasible = result.status == distributors.Status.INFEASIBLE
    assert infeasible.sum() >= 20
    assert all("Farkas certificate" in text for text in result.messages[infeasible])
    assert (result.solver.solver_status[infeasible] == "").all()  # no backend ran on them
