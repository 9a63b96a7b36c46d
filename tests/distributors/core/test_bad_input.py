"""Clear errors for bad usage; per-instance statuses for bad numbers and solver failures."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

import distributors
from distributors import SolverNotAvailableError, Status, UnknownDistributorError
from tests.conftest import well_conditioned


def test_unknown_name_lists_the_registered_ones():
    with pytest.raises(UnknownDistributorError) as error:
        distributors.get("mu3")
    assert "'mu3'" in str(error.value)
    for name in ("mu", "mu2", "min-norm", "qp-cvxpy"):
        assert name in str(error.value)


def test_missing_qp_solver_names_installed_ones_and_how_to_install():
    with pytest.raises(SolverNotAvailableError) as error:
        distributors.get("qp", solver="gurobi")
    message = str(error.value)
    assert "gurobi" in message and "pip install gurobipy" in message
    assert "quadprog" in message and "daqp" in message


def test_missing_cvxpy_solver():
    with pytest.raises(SolverNotAvailableError, match="NOT_A_SOLVER"):
        distributors.get("qp-cvxpy", solver="not_a_solver")


def test_bad_options_raise_at_construction():
    with pytest.raises(ValueError, match="power"):
        distributors.get("mu", power=0.5)
    with pytest.raises(ValueError, match="weighting"):
        distributors.get("mu", weighting="volume")
    with pytest.raises(ValueError, match="weights"):
        distributors.get("min-norm", weights=[1.0, -1.0])
    with pytest.raises(ValueError, match="smoothing"):
        distributors.get("smooth-qp", smoothing=-1)
    with pytest.raises(ValueError, match="primary"):
        distributors.get("master-slave", primary=(1, 1))


def test_master_slave_primary_set_must_fit_the_problem(rng):
    gamma, wrench = well_conditioned(rng, 2, 4, 2)
    with pytest.raises(ValueError, match=r"primary = \(0, 5\)"):
        distributors.get("master-slave", primary=(0, 5)).distribute(gamma, wrench)


def test_master_slave_with_a_singular_set_is_singular(rng):
    gamma, wrench = well_conditioned(rng, 3, 4, 2)
    gamma[1, 3] = 2 * gamma[1, 2]  # set 3,4 singular while Γ keeps rank 2
    result = distributors.get("master-slave", primary=(2, 3)).distribute(gamma, wrench)
    np.testing.assert_array_equal(result.status, [Status.OK, Status.SINGULAR, Status.OK])
    assert "3,4" in result.messages[1]


def test_a_solver_exception_fails_one_instance_and_keeps_the_message(rng, monkeypatch):
    gamma, wrench = well_conditioned(rng, 5, 4, 2)
    wrench[2] = [7.0, 7.0]
    original = qpsolvers.solve_problem

    def flaky(problem, solver, **kwargs):
        if problem.b[0] == problem.b[1]:  # instance 2 (equal components survive the unit scaling)
            raise RuntimeError("backend exploded")
        return original(problem, solver, **kwargs)

    monkeypatch.setattr(qpsolvers, "solve_problem", flaky)
    result = distributors.get("qp-quadprog", direct=False).distribute(gamma, wrench)
    np.testing.assert_array_equal(result.status, [0, 0, Status.FAILED, 0, 0])
    assert "backend exploded" in result.messages[2]
    assert np.isnan(result.torques[2]).all() and np.isfinite(result.torques[[0, 1, 3, 4]]).all()


def test_a_lying_solver_is_caught_by_the_recheck(rng, monkeypatch):
    gamma, wrench = well_conditioned(rng, 3, 4, 2)
    original = qpsolvers.solve_problem

    def liar(problem, solver, **kwargs):
        solution = original(problem, solver, **kwargs)
        solution.x = solution.x + 1e-3
        return solution

    monkeypatch.setattr(qpsolvers, "solve_problem", liar)
    result = distributors.get("qp-quadprog", direct=False).distribute(gamma, wrench)
    assert np.all(result.status == Status.FAILED)
    assert all("inaccurate" in m for m in result.messages)


def test_status_counts_and_zero_size_batches():
    result = distributors.get("mu").distribute(np.zeros((0, 4, 2)), np.zeros((0, 2)))
    assert result.torques.shape == (0, 4)
    assert result.status_counts()["OK"] == 0
    single = distributors.get("mu").distribute(np.eye(2), [1.0, 2.0])
    assert single.status.shape == () and single.status_counts()["OK"] == 1


def test_register_a_custom_distributor():
    class Halves(distributors.Distributor):
        def _solve(self, problem):
            return distributors.SolveOutput(torques=distributors.get("min-norm")._solve(problem).torques)

    distributors.register("test-halves", Halves, description="test", replace=True)
    try:
        assert "test-halves" in distributors.names()
        result = distributors.get("test-halves").distribute(np.eye(2), [1.0, 2.0])
        np.testing.assert_allclose(result.torques, [1.0, 2.0])
        with pytest.raises(ValueError, match="already registered"):
            distributors.register("test-halves", Halves)
    finally:
        distributors.unregister("test-halves")
    assert "test-halves" not in distributors.names()
