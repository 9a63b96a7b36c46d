"""The clarabel backend: Clarabel (interior point, conic), called directly or through qpsolvers."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from distributors.backends import Backend, instance_rows
from distributors.checks.pipeline import InstanceAnswer
from distributors.core.problem import Array, ForceProblem


def direct(weights: Array, settings: dict[str, Any] | None = None) -> Callable[[ForceProblem], Callable[[int], InstanceAnswer]]:
    """min ½τᵀWτ s.t. Γᵀτ = w and the finite limits, by a new ``clarabel.DefaultSolver`` per instance, built from
    the very matrices and cones qpsolvers' ``clarabel_solve_problem`` gives it: the rows [Γᵀ; G] in CSC (G τ ≤ h
    the finite limits), the right-hand side [w; h], a zero cone of d rows and a non-negative cone of the others.

    The answers, statuses and status texts are those of the qpsolvers path, bit for bit (same data, same settings);
    what is saved is qpsolvers' problem object, its dense-to-sparse conversions and the warning each of them
    raises. The iteration count is Clarabel's own (qpsolvers does not pass it on).
    """
    from scipy import sparse

    cost = sparse.csc_matrix(np.diag(weights))
    options = dict(settings or {})

    def prepare(problem: ForceProblem) -> Callable[[int], InstanceAnswer]:
        import clarabel

        n_actuators, task_dim = problem.n_actuators, problem.task_dim
        linear = np.zeros(n_actuators)
        solved = clarabel.SolverStatus.Solved

        def solve(k: int) -> InstanceAnswer:
            gamma, wrench, inequality, bound = instance_rows(problem, k)
            cones = [clarabel.ZeroConeT(task_dim)]
            if inequality is None:
                rows, right = gamma.T, wrench
            else:
                rows, right = np.vstack((gamma.T, inequality)), np.concatenate((wrench, bound))
                cones.append(clarabel.NonnegativeConeT(bound.shape[0]))
            chosen = clarabel.DefaultSettings()
            chosen.verbose = False
            for key, value in options.items():
                setattr(chosen, key, value)
            result = clarabel.DefaultSolver(cost, linear, sparse.csc_matrix(rows), right, cones, chosen).solve()
            iterations = int(result.iterations)
            if result.status != solved:
                return None, f"not solved ({result.status})", {"iterations": iterations}
            return np.array(result.x), "solved", {"iterations": iterations}

        return solve

    return prepare


BACKEND = Backend(
    name="clarabel",
    install_hint="pip install clarabel",
    settings={"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
    rtol=1e-8,
    time_limit_key="time_limit",
    direct=direct,
    registered=True,
    cvxpy_settings={"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
)
