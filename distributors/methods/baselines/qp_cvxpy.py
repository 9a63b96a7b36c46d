"""The limits QP through cvxpy: built once per (r, d, limit pattern) as a parameterised (DPP) problem, re-solved.

Registered as ``qp-cvxpy``. Same problem as :mod:`distributors.methods.baselines.qp`, same
pipeline (:mod:`distributors.checks.pipeline`): every answer is re-checked from the
problem data, including the KKT conditions.
"""

from __future__ import annotations

import copy
import threading
from collections.abc import Sequence
from typing import Any

import numpy as np

from distributors.backends import backend as backend_record
from distributors.backends import install_hint
from distributors.checks.pipeline import DEFAULT_TIME_LIMIT, Tolerances, per_instance_stage, solve_in_stages, validated_time_limit
from distributors.core.capabilities import Guarantees, Performance
from distributors.core.distributor import Capabilities, Distributor, SolveOutput
from distributors.core.errors import SolverNotAvailableError
from distributors.core.problem import Array, ForceProblem
from distributors.methods.baselines.qp import diagonal_weights, kkt_check, validated_weights


class CvxpyQuadraticProgram(Distributor):
    """The QP of :class:`QuadraticProgram` through cvxpy, built once and re-solved.

    For each (r, d) and pattern of finite limits, one parameterised problem
    (DPP: Γᵀ, w and the limits are cvxpy Parameters) is built and cached on
    the instance (one set per thread, so that several threads may share one
    object); each problem instance only assigns parameter values and
    re-solves. Registered as ``qp-cvxpy``.

    Parameters
    ----------
    solver : str
        A cvxpy solver name, e.g. 'CLARABEL' (default) or 'OSQP'.
    weights : sequence of float, optional
        Positive diagonal of W. Default: all ones.
    solver_options : dict, optional
        Extra keyword arguments for ``Problem.solve``.
    time_limit : float, optional
        Seconds per instance before it is stopped as ``FAILED`` ("timeout");
        None for no limit.
    rcond : float, optional
        Rank threshold of Γ (see :class:`Distributor`).
    """

    capabilities = Capabilities(
        guarantees=Guarantees(
            honours_limits=True,
            solves_rank_deficient=True,
            balances_wrench=True,
            deterministic=True,
            unique_solution=True,
            complete=True,
        ),
        tolerances=Tolerances(equilibrium_rtol=1e-8, limit_atol=1e-8),
        performance=Performance(cost="slow"),
        family="baseline",
    )

    def __init__(
        self,
        solver: str = "CLARABEL",
        *,
        weights: Sequence[float] | None = None,
        solver_options: dict[str, Any] | None = None,
        time_limit: float | None = DEFAULT_TIME_LIMIT,
        rcond: float | None = None,
    ) -> None:
        import cvxpy

        solver = solver.upper()
        if solver not in cvxpy.installed_solvers():
            raise SolverNotAvailableError(
                f"cvxpy solver {solver!r} is not installed. Installed: {', '.join(cvxpy.installed_solvers())}. "
                f"To install it: {install_hint(solver, 'see the cvxpy installation guide')}"
            )
        super().__init__(rcond=rcond)
        self.solver = solver
        self.weights = validated_weights(weights)
        self.solver_options = dict(solver_options or {})
        self.time_limit = validated_time_limit(time_limit)
        self._local = threading.local()  # one set of built problems per thread: a cvxpy problem is not thread-safe

    def __deepcopy__(self, memo: dict) -> CvxpyQuadraticProgram:
        """A copy with the same options and no built problems (they belong to the threads that built them)."""
        twin = copy.copy(self)
        twin.__dict__.update(copy.deepcopy({key: value for key, value in vars(self).items() if key != "_local"}, memo))
        twin._local = threading.local()
        return twin

    def _build(self, n_actuators: int, task_dim: int, lower_mask: tuple[bool, ...], upper_mask: tuple[bool, ...]):
        import cvxpy as cp

        key = (n_actuators, task_dim, lower_mask, upper_mask)
        if not hasattr(self._local, "problems"):
            self._local.problems = {}
        problems = self._local.problems
        if key not in problems:
            torques = cp.Variable(n_actuators)
            gamma_t = cp.Parameter((task_dim, n_actuators))
            wrench = cp.Parameter(task_dim)
            root = np.sqrt(diagonal_weights(self.weights, n_actuators))
            constraints = [gamma_t @ torques == wrench]
            lower = upper = None
            lower_index = np.flatnonzero(lower_mask)
            upper_index = np.flatnonzero(upper_mask)
            if lower_index.size:
                lower = cp.Parameter(lower_index.size)
                constraints.append(torques[lower_index] >= lower)
            if upper_index.size:
                upper = cp.Parameter(upper_index.size)
                constraints.append(torques[upper_index] <= upper)
            objective = cp.Minimize(0.5 * cp.sum_squares(cp.multiply(root, torques)))
            qp = cp.Problem(objective, constraints)
            problems[key] = (qp, torques, gamma_t, wrench, lower, upper, lower_index, upper_index)
        return problems[key]

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        import cvxpy as cp

        n_actuators, task_dim = problem.n_actuators, problem.task_dim
        settings = {**backend_record(self.solver.lower()).cvxpy_settings, **self.solver_options}
        if self.time_limit is not None and self.solver == "CLARABEL":
            settings.setdefault("time_limit", self.time_limit)

        def solve_instance(gamma: Array, wrench: Array, lower: Array | None, upper: Array | None):
            lower_mask = tuple(bool(x) for x in (np.isfinite(lower) if lower is not None else np.zeros(n_actuators, bool)))
            upper_mask = tuple(bool(x) for x in (np.isfinite(upper) if upper is not None else np.zeros(n_actuators, bool)))
            qp, torques, gamma_t, wrench_p, lower_p, upper_p, lower_index, upper_index = self._build(
                n_actuators, task_dim, lower_mask, upper_mask
            )
            gamma_t.value = gamma.T
            wrench_p.value = wrench
            if lower_p is not None:
                lower_p.value = lower[lower_index]
            if upper_p is not None:
                upper_p.value = upper[upper_index]
            try:
                qp.solve(solver=self.solver, **settings)
            except cp.error.SolverError as error:
                return None, f"solver error: {error}", {}
            found = qp.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)
            iterations = getattr(qp.solver_stats, "num_iters", None)
            return (torques.value if found else None), str(qp.status), {"iterations": iterations}

        stage = per_instance_stage(
            solve_instance, time_limit=self.time_limit, optimality=kkt_check(diagonal_weights(self.weights, n_actuators))
        )
        return solve_in_stages(problem, [stage], Tolerances(1e-8, self.capabilities.limit_atol))[0]
