"""Smooth torques along a trajectory: a QP that penalises the change of τ.

For an ordered batch τ_1, τ_2, ... (a trajectory along the last batch axis),
instance k solves

    min ‖τ_k‖² + λ ‖τ_k − τ_{k−1}‖²  s.t. Γ_kᵀ τ_k = w_k (eq. 7), lower ≤ τ_k ≤ upper,

with τ_{k−1} the previous accepted answer (none for the first instance, or
after instances without a solution). One OSQP solver per trajectory is set up
once and updated in place, so each step is warm-started from the last.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
import scipy.sparse as sparse

from distributors.backends import backend
from distributors.checks.pipeline import (
    DEFAULT_TIME_LIMIT,
    Attempt,
    Tolerances,
    per_instance_stage,
    proven_infeasible_message,
    solve_in_stages,
    validated_time_limit,
)
from distributors.checks.verification import proven_infeasible
from distributors.core.capabilities import Guarantees, Needs
from distributors.core.distribution import Status, blank_texts
from distributors.core.distributor import Capabilities, Distributor, SolveOutput
from distributors.core.problem import Array, ForceProblem


def _constraint_matrix(gamma: Array) -> sparse.csc_matrix:
    """[Γᵀ; I] (d + r, r) in CSC with every entry of Γ stored, zeros included.

    A fixed sparsity pattern lets OSQP update the values in place.
    """
    n_actuators, task_dim = gamma.shape
    indptr = np.arange(0, (task_dim + 1) * (n_actuators + 1), task_dim + 1)
    indices = np.concatenate([np.r_[np.arange(task_dim), task_dim + j] for j in range(n_actuators)])
    return sparse.csc_matrix((_constraint_values(gamma), indices, indptr), shape=(task_dim + n_actuators, n_actuators))


def _constraint_values(gamma: Array) -> Array:
    return np.hstack([gamma, np.ones((gamma.shape[0], 1))]).ravel()


class SmoothQuadraticProgram(Distributor):
    """min ‖τ_k‖² + λ‖τ_k − τ_{k−1}‖² with equilibrium and limits, along a trajectory.

    The last batch axis is the trajectory; other leading axes are independent
    trajectories. Instances are solved in order with OSQP (polished, tight
    tolerances), warm-started from the previous step. Registered as
    ``smooth-qp``. With λ = 0 every step is the minimum-norm QP.

    Parameters
    ----------
    smoothing : float
        λ ≥ 0.
    time_limit : float, optional
        Seconds per instance before it is stopped as ``FAILED`` ("timeout");
        None for no limit.
    rcond : float, optional
        Rank threshold of Γ (see :class:`Distributor`).
    """

    capabilities = Capabilities(
        needs=Needs(needs_ordered_batch=True),
        guarantees=Guarantees(honours_limits=True, balances_wrench=True, deterministic=True, unique_solution=True, complete=True),
        tolerances=Tolerances(equilibrium_rtol=1e-8, limit_atol=1e-8),
        family="trajectory",
    )

    def __init__(
        self, smoothing: float = 1.0, *, time_limit: float | None = DEFAULT_TIME_LIMIT, rcond: float | None = None
    ) -> None:
        if not np.isfinite(smoothing) or smoothing < 0:
            raise ValueError(f"smoothing must be a finite number >= 0; got {smoothing!r}")
        super().__init__(rcond=rcond)
        self.smoothing = float(smoothing)
        self.time_limit = validated_time_limit(time_limit)

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        import osqp

        algebra = osqp.default_algebra()  # what osqp.OSQP() picks, looked up once (each look-up tries absent imports)
        n_actuators = problem.n_actuators
        length = problem.batch_shape[-1] if problem.batch_shape else 1
        trajectory = problem.flat_index // max(length, 1)
        hessian = sparse.triu(sparse.identity(n_actuators) * 2.0 * (1.0 + self.smoothing), format="csc")
        state: dict[str, Any] = {"k": 0, "trajectory": None, "solver": None, "previous": None}
        # OSQP runs up to its iteration limit on an instance its limits cannot balance: those proven so are not given to
        # it, and leave the warm start as its failure would (a new solver for the next step, the same previous τ)
        infeasible, proofs = proven_infeasible(problem.gamma, problem.wrench, problem.lower, problem.upper)

        def solve_instance(gamma: Array, wrench: Array, lower: Array | None, upper: Array | None):
            k = state["k"]
            state["k"] += 1
            if trajectory[k] != state["trajectory"]:
                state.update(trajectory=trajectory[k], solver=None, previous=None)
            if infeasible[k]:
                state["solver"] = None
                return None, "not run: proven infeasible", {"iterations": 0}
            low = np.r_[wrench, np.full(n_actuators, -np.inf) if lower is None else lower]
            high = np.r_[wrench, np.full(n_actuators, np.inf) if upper is None else upper]
            previous = state["previous"]
            linear = np.zeros(n_actuators) if previous is None else -2.0 * self.smoothing * previous
            if state["solver"] is None:
                solver = osqp.OSQP(algebra=algebra)
                settings = dict(backend("osqp").settings, verbose=False, time_limit=self.time_limit or 0.0)
                solver.setup(hessian, linear, _constraint_matrix(gamma), low, high, **settings)
                state["solver"] = solver
            else:
                solver = state["solver"]
                solver.update(q=linear, Ax=_constraint_values(gamma), l=low, u=high)
            result = solver.solve(raise_error=False)  # a failed solve is a status, as it always was (no warning)
            solved = result.info.status == "solved"
            if solved:
                state["previous"] = np.array(result.x)
            else:  # an infeasible or failed step leaves iterates that would poison the next warm start
                state["solver"] = None
            return (np.array(result.x) if solved else None), str(result.info.status), {"iterations": result.info.iter}

        stage = per_instance_stage(solve_instance, time_limit=self.time_limit, scaling="batch")
        stage = replace(stage, attempt=_with_proofs(stage.attempt, infeasible, proofs))
        tolerances = Tolerances(self.capabilities.equilibrium_rtol, self.capabilities.limit_atol)
        return solve_in_stages(problem, [stage], tolerances)[0]


def _with_proofs(attempt: Callable[[ForceProblem], Attempt], infeasible: np.ndarray, proofs: np.ndarray):
    """``attempt`` (on the whole batch, in order) with the instances proven ``infeasible`` settled as INFEASIBLE by
    their proofs, so that the pipeline does not prove them again among the unsolved."""

    def proven(problem: ForceProblem) -> Attempt:
        if problem.size != infeasible.size:  # the stage is the only one, and no instance is settled before it
            raise ValueError(f"the attempt got {problem.size} instances; the proofs are of {infeasible.size}")
        found = attempt(problem)
        verdict = np.where(infeasible, Status.INFEASIBLE, Status.OK if found.verdict is None else found.verdict).astype(np.int8)
        messages = found.messages.copy() if found.messages is not None else blank_texts(problem.size)
        for k in np.flatnonzero(infeasible):
            messages[k] = proven_infeasible_message(proofs[k], found.report.solver_status[k])
        return replace(found, verdict=verdict, messages=messages)

    return proven
