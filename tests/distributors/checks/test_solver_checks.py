"""Solvers are judged by the problem data: time limits, KKT re-checks, and what they claimed."""

from __future__ import annotations

import time

import numpy as np
import pytest
import qpsolvers

import distributors
from distributors import Status
from distributors.checks.pipeline import Tolerances, per_instance_stage, solve_in_stages
from distributors.checks.verification import qp_optimality
from distributors.core.problem import prepare_problem
from tests.conftest import well_conditioned


def test_a_hanging_solver_is_stopped_and_recorded_as_timeout(rng, monkeypatch):
    gamma, wrench = well_conditioned(rng, 4, 4, 2)
    wrench[1] = [3.0, 3.0]
    original = qpsolvers.solve_problem

    def hangs(problem, solver, **kwargs):
        if problem.b[0] == problem.b[1]:  # instance 1
            time.sleep(60)
        return original(problem, solver, **kwargs)

    monkeypatch.setattr(qpsolvers, "solve_problem", hangs)
    result = distributors.get("qp-quadprog", direct=False, time_limit=0.3).distribute(gamma, wrench)
    np.testing.assert_array_equal(result.status, [Status.OK, Status.FAILED, Status.OK, Status.OK])
    assert result.messages[1].startswith("timeout")
    assert not result.solver.claimed_solved[1]


def test_a_slow_answer_past_the_limit_is_a_timeout_even_if_it_is_right():
    problem = prepare_problem(np.array([[1.0], [1.0]]), np.array([2.0]))

    def slow_but_right(gamma, wrench, lower, upper):
        started = time.perf_counter()
        while time.perf_counter() - started < 0.05:  # busy, so that no signal is needed to notice
            pass
        return np.array([0.5, 0.5]) * wrench[0] / gamma[0, 0], "solved", {}

    tolerances = Tolerances(equilibrium_rtol=1e-9, limit_atol=1e-9)
    strict = per_instance_stage(slow_but_right, time_limit=0.01, scaling="none")
    output, _ = solve_in_stages(problem, [strict], tolerances)
    assert output.status[0] == Status.FAILED and output.messages[0].startswith("timeout")
    relaxed, _ = solve_in_stages(problem, [per_instance_stage(slow_but_right, time_limit=None, scaling="none")], tolerances)
    assert relaxed.status[0] == Status.OK
    np.testing.assert_allclose(relaxed.torques[0], [1.0, 1.0])


def null_space(matrix):
    _, _, vt = np.linalg.svd(matrix)
    return vt[matrix.shape[0] :].T


def test_a_balanced_but_not_optimal_answer_fails_the_kkt_check(rng, monkeypatch):
    gamma, wrench = well_conditioned(rng, 3, 4, 2)
    original = qpsolvers.solve_problem

    def suboptimal(problem, solver, **kwargs):
        solution = original(problem, solver, **kwargs)
        solution.x = solution.x + 0.1 * null_space(problem.A)[:, 0]  # still Γᵀτ = w
        return solution

    monkeypatch.setattr(qpsolvers, "solve_problem", suboptimal)
    result = distributors.get("qp-quadprog", direct=False).distribute(gamma, wrench)
    assert np.all(result.status == Status.FAILED)
    assert all("not optimal" in message for message in result.messages)
    assert result.solver.claimed_solved.all()


def test_kkt_check_by_hand():
    # min ½‖τ‖² s.t. τ1 + τ2 + τ3 = 3 with τ1 ≤ 0.5: τ = (0.5, 1.25, 1.25), λ = 1.25, ν1 = 0.5 − 1.25 < 0 at the upper limit
    gamma, weights = np.ones((3, 1)), np.ones(3)
    optimum = np.array([0.5, 1.25, 1.25])
    upper = np.array([0.5, np.inf, np.inf])
    assert qp_optimality(gamma, optimum, weights, None, upper) == ""
    # the same point against a *lower* limit of 0.5 is not optimal: the optimum (1, 1, 1) is inside
    lower = np.array([0.5, -np.inf, -np.inf])
    assert "wrong sign" in qp_optimality(gamma, optimum, weights, lower, None)
    assert "stationarity" in qp_optimality(gamma, np.array([1.5, 1.0, 0.5]), weights, None, None)
    assert qp_optimality(gamma, np.ones(3), weights, None, None) == ""


@pytest.mark.parametrize("name", ["qp-quadprog", "qp-daqp", "qp-osqp", "qp-clarabel", "qp-cvxpy"])
def test_kkt_check_raises_no_false_alarm_with_active_limits(name, rng):
    gamma, wrench = well_conditioned(rng, 100, 4, 2)
    result = distributors.get(name).distribute(gamma, wrench, -0.6, 0.6)
    assert not any("not optimal" in message for message in result.messages)
    active = np.isclose(np.abs(result.torques[result.ok]), 0.6).any(axis=1)
    assert active.sum() >= 3 and (result.status == Status.INFEASIBLE).any()


def test_quadprog_called_directly_equals_quadprog_through_qpsolvers(rng):
    gamma, wrench = well_conditioned(rng, 200, 4, 2)
    for limits in ((None, None), (-0.6, 0.6), (np.array([-0.5, -np.inf, -1.0, -0.7]), np.array([np.inf, 0.6, 1.0, 0.7]))):
        direct = distributors.get("qp-quadprog").distribute(gamma, wrench, *limits)
        through = distributors.get("qp-quadprog", direct=False).distribute(gamma, wrench, *limits)
        np.testing.assert_array_equal(direct.status, through.status)
        np.testing.assert_allclose(direct.torques[direct.ok], through.torques[through.ok], rtol=1e-12, atol=1e-14)


def test_feasibility_lp_agrees_with_scipy_linprog(rng):
    from scipy.optimize import linprog

    from distributors.checks.verification import FeasibilityLP

    checker = FeasibilityLP(4, 2)
    verdicts = []
    for _ in range(300):
        gamma, wrench = well_conditioned(rng, 1, 4, 2)
        limit = rng.uniform(0.2, 1.5)
        scale = 10.0 ** rng.uniform(-6, 6)
        ours = checker(gamma[0] * scale, wrench[0], -limit / scale * np.ones(4), limit / scale * np.ones(4))
        theirs = linprog(np.zeros(4), A_eq=gamma[0].T, b_eq=wrench[0], bounds=[(-limit, limit)] * 4, method="highs").status == 0
        assert ours == theirs
        verdicts.append(ours)
    assert 0 < sum(verdicts) < len(verdicts)


@pytest.mark.parametrize("limits", ["none", "symmetric", "tension", "mixed"])
def test_batched_qp_equals_quadprog(limits, rng):
    gamma, wrench = well_conditioned(rng, 600, 4, 2)
    wrench *= 0.5
    lower = upper = None
    if limits == "symmetric":
        lower, upper = -0.6, 0.6
    elif limits == "tension":
        lower, upper = np.full(4, 0.1), np.full(4, 10.0)
    elif limits == "mixed":
        lower, upper = np.array([-0.5, -np.inf, 0.0, -1.0]), np.array([np.inf, 0.4, 2.0, 1.0])
    batched = distributors.get("qp-batched").distribute(gamma, wrench, lower, upper)
    exact = distributors.get("qp-quadprog").distribute(gamma, wrench, lower, upper)
    np.testing.assert_array_equal(batched.status, exact.status)
    np.testing.assert_allclose(batched.torques[exact.ok], exact.torques[exact.ok], rtol=1e-9, atol=1e-11)
    if limits == "none":
        assert batched.info["batched"].all() and (batched.solver.iterations <= 1).all()  # one solve, at most one polish
    else:
        assert batched.info["batched"][exact.ok].mean() > 0.9  # the dual method settles nearly every feasible instance
