"""Minimum peak torque: min maxᵢ |τᵢ| s.t. Γᵀτ = w (and limits), an LP.

The answer is the lower bound on peak torque at each instance: no τ that
balances w (eq. 7) within the same limits has a smaller ∞-norm. The benchmark
reports every other method's gap to it.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

from distributors.base import Capabilities, Distributor, SolveOutput
from distributors.problem import Array, ForceProblem
from distributors.qp import solve_each


class MinimumPeak(Distributor):
    """min t s.t. Γᵀτ = w, −t ≤ τᵢ ≤ t, lower ≤ τ ≤ upper, solved with HiGHS.

    Variables (τ, t); HiGHS through ``scipy.optimize.linprog(method=...)``.
    The minimiser need not be unique (only the peak is); HiGHS is
    deterministic, so repeated calls agree. Registered as ``min-max``.

    Parameters
    ----------
    method : str
        'highs' (HiGHS chooses), 'highs-ds' (dual simplex) or 'highs-ipm'.
    rcond : float, optional
        Rank threshold of Γ (see :class:`Distributor`).

    Notes
    -----
    ``info['peak']`` holds the optimal t per instance.
    """

    capabilities = Capabilities(honours_limits=True, closed_form=False, equilibrium_rtol=1e-9, limit_atol=1e-9)

    def __init__(self, method: str = "highs-ds", *, rcond: float | None = None) -> None:
        if method not in ("highs", "highs-ds", "highs-ipm"):
            raise ValueError(f"method must be 'highs', 'highs-ds' or 'highs-ipm'; got {method!r}")
        super().__init__(rcond=rcond)
        self.method = method

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        n_actuators, task_dim = problem.n_actuators, problem.task_dim
        cost = np.zeros(n_actuators + 1)
        cost[-1] = 1.0
        eye = np.eye(n_actuators)
        peak_rows = np.block([[eye, -np.ones((n_actuators, 1))], [-eye, -np.ones((n_actuators, 1))]])
        peak_bounds = np.zeros(2 * n_actuators)

        def solve_instance(gamma: Array, wrench: Array, lower: Array | None, upper: Array | None):
            equality = np.hstack([gamma.T, np.zeros((task_dim, 1))])
            low = np.full(n_actuators, -np.inf) if lower is None else lower
            high = np.full(n_actuators, np.inf) if upper is None else upper
            bounds = [(None if np.isinf(a) else a, None if np.isinf(b) else b) for a, b in zip(low, high)]
            bounds.append((0.0, None))
            result = linprog(cost, A_ub=peak_rows, b_ub=peak_bounds, A_eq=equality, b_eq=wrench,
                             bounds=bounds, method=self.method)
            answer = result.x[:n_actuators] if result.status == 0 else None
            return answer, result.message, {"iterations": getattr(result, "nit", -1)}

        output = solve_each(problem, solve_instance, equilibrium_rtol=self.capabilities.equilibrium_rtol,
                            limit_atol=self.capabilities.limit_atol)
        output.per_instance["peak"] = np.max(np.abs(output.torques), axis=1)
        return output
