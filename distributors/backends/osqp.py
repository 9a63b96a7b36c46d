"""The osqp backend: OSQP (ADMM, sparse), called directly or through qpsolvers.

Its defaults are off by about 1e-2 on these problems, hence the tight
tolerances and polishing; its answers are held to 1e-8.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from distributors.backends import Backend, instance_rows
from distributors.checks.pipeline import InstanceAnswer
from distributors.core.problem import Array, ForceProblem


def direct(weights: Array, settings: dict[str, Any] | None = None) -> Callable[[ForceProblem], Callable[[int], InstanceAnswer]]:
    """min ½τᵀWτ s.t. Γᵀτ = w and the finite limits, by a new ``osqp.OSQP`` per instance, set up with the very
    matrices qpsolvers would give it: A = [G; Γᵀ] (G τ ≤ h the finite limits), l = [−∞; w], u = [h; w].

    The answers are those of the qpsolvers path, bit for bit (same data, same settings, no warm start from another
    instance); what is saved is qpsolvers' building and checking of the problem, a sixth to a third of a call's time
    on the built-in paths (measured interleaved against the qpsolvers path). The linear-algebra backend is the one
    ``osqp.OSQP()`` would choose, looked up once per batch instead of once per instance (each look-up tries to import
    the CUDA and MKL backends, about 0.1 ms when they are absent).
    """
    from scipy import sparse

    cost = sparse.csc_matrix(np.diag(weights))
    options = {"verbose": False, **(settings or {})}

    def prepare(problem: ForceProblem) -> Callable[[int], InstanceAnswer]:
        import osqp

        algebra = osqp.default_algebra()  # the one osqp.OSQP() picks, found once: each pick tries to import the absent ones
        n_actuators = problem.n_actuators
        linear = np.zeros(n_actuators)
        solved = osqp.SolverStatus.OSQP_SOLVED

        def solve(k: int) -> InstanceAnswer:
            gamma, wrench, inequality, bound = instance_rows(problem, k)
            if inequality is None:
                rows, low, high = gamma.T, wrench, wrench
            else:
                rows = np.vstack((inequality, gamma.T))
                low = np.concatenate((np.full(bound.shape, -np.inf), wrench))
                high = np.concatenate((bound, wrench))
            solver = osqp.OSQP(algebra=algebra)
            solver.setup(P=cost, q=linear, A=sparse.csc_matrix(rows), l=low, u=high, **options)
            result = solver.solve(raise_error=False)  # a failed solve is a status, as it always was (no warning)
            iterations = int(getattr(result.info, "iter", -1))
            if result.info.status_val != solved:
                return None, f"not solved ({result.info.status})", {"iterations": iterations}
            return result.x, "solved", {"iterations": iterations}

        return solve

    return prepare


BACKEND = Backend(
    name="osqp",
    install_hint="pip install osqp",
    settings={
        "eps_abs": 1e-10,
        "eps_rel": 1e-10,
        "eps_prim_inf": 1e-12,
        "eps_dual_inf": 1e-12,
        "polishing": True,
        "max_iter": 200_000,
    },
    rtol=1e-8,
    time_limit_key="time_limit",
    direct=direct,
    registered=True,
    cvxpy_settings={"eps_abs": 1e-10, "eps_rel": 1e-10, "polish": True, "max_iter": 200_000},
    certify_first=True,
)
