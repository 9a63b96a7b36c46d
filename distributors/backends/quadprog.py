"""The quadprog backend: Goldfarb–Idnani, an exact dense active-set method; called directly, or through qpsolvers."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from distributors.backends import Backend
from distributors.checks.pipeline import InstanceAnswer
from distributors.core.problem import Array, ForceProblem

_LIMIT_BLOCKS: dict[tuple[int, bytes, bytes], Array] = {}


def limit_block(n_actuators: int, lower_finite: npt.NDArray[np.bool_], upper_finite: npt.NDArray[np.bool_]) -> Array:
    """[I_lower, −I_upper]: the columns of quadprog's Cᵀτ ≥ b for the finite limits (cached per pattern)."""
    key = (n_actuators, lower_finite.tobytes(), upper_finite.tobytes())
    block = _LIMIT_BLOCKS.get(key)
    if block is None:
        eye = np.eye(n_actuators)
        block = np.concatenate((eye[:, lower_finite], -eye[:, upper_finite]), axis=1)
        _LIMIT_BLOCKS[key] = block
    return block


def solve_one(cost: Array, gamma: Array, wrench: Array, lower: Array | None, upper: Array | None) -> InstanceAnswer:
    """min ½τᵀWτ with Γᵀτ = w and the finite limits, by ``quadprog.solve_qp`` (Goldfarb–Idnani)."""
    import quadprog

    n_actuators = gamma.shape[0]
    none = np.zeros(n_actuators, dtype=bool)
    lower_finite = none if lower is None else np.isfinite(lower)
    upper_finite = none if upper is None else np.isfinite(upper)
    if lower_finite.any() or upper_finite.any():
        constraints = np.concatenate((gamma, limit_block(n_actuators, lower_finite, upper_finite)), axis=1)
        rhs = np.concatenate(
            (
                wrench,
                lower[lower_finite] if lower is not None else wrench[:0],
                -upper[upper_finite] if upper is not None else wrench[:0],
            )
        )
    else:
        constraints, rhs = gamma, wrench
    try:
        solution, _, _, iterations, _, _ = quadprog.solve_qp(cost, np.zeros(n_actuators), constraints, rhs, gamma.shape[1])
    except ValueError as error:  # "constraints are inconsistent, no solution" and the like
        return None, f"not solved ({error})", {}
    return solution, "solved", {"iterations": iterations[0]}


def direct(weights: Array, settings: dict[str, Any] | None = None) -> Callable[[ForceProblem], Callable[[int], InstanceAnswer]]:
    """quadprog's constraint matrices [Γ, I_lower, −I_upper] and right-hand sides for a whole batch, built at once.

    When every instance has the same pattern of finite limits (the usual case)
    the loop only calls ``quadprog.solve_qp``; otherwise each instance builds
    its own (:func:`solve_one`).
    """
    cost = np.diag(weights)

    def prepare(problem: ForceProblem) -> Callable[[int], InstanceAnswer]:
        import quadprog

        gamma, wrench, lower, upper = problem.gamma, problem.wrench, problem.lower, problem.upper
        count, n_actuators, task_dim = gamma.shape
        none = np.zeros((count, n_actuators), dtype=bool)
        lower_finite = none if lower is None else np.isfinite(lower)
        upper_finite = none if upper is None else np.isfinite(upper)
        shared = (lower_finite == lower_finite[:1]).all() and (upper_finite == upper_finite[:1]).all()
        if not shared:
            return lambda k: solve_one(
                cost, gamma[k], wrench[k], None if lower is None else lower[k], None if upper is None else upper[k]
            )
        block = limit_block(n_actuators, lower_finite[0], upper_finite[0])
        constraints = np.concatenate((gamma, np.broadcast_to(block, (count,) + block.shape)), axis=2)
        rhs = np.concatenate(
            (
                wrench,
                lower[:, lower_finite[0]] if lower is not None else wrench[:, :0],
                -upper[:, upper_finite[0]] if upper is not None else wrench[:, :0],
            ),
            axis=1,
        )
        linear = np.zeros(n_actuators)

        def solve(k: int) -> InstanceAnswer:
            try:
                solution, _, _, iterations, _, _ = quadprog.solve_qp(cost, linear, constraints[k], rhs[k], task_dim)
            except ValueError as error:  # "constraints are inconsistent, no solution" and the like
                return None, f"not solved ({error})", {}
            return solution, "solved", {"iterations": iterations[0]}

        return solve

    return prepare


BACKEND = Backend(name="quadprog", install_hint="pip install quadprog", direct=direct, registered=True, cost="per-instance")
