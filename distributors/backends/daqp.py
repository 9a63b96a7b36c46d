"""The daqp backend: a dual active-set method, exact and dense; called directly (limits as simple bounds) or through qpsolvers."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from distributors.backends import Backend
from distributors.checks.pipeline import InstanceAnswer
from distributors.core.problem import Array, ForceProblem

EQUALITY = 5
"""daqp's sense flag for a constraint that is active and stays so: an equality."""

INFINITY = 1e30
"""daqp's infinite bound."""

EXIT_FLAGS = {-1: "infeasible", -2: "cycling", -3: "unbounded", -4: "iteration limit", -5: "non-convex", -6: "overdetermined"}


def direct(weights: Array, settings: dict[str, Any] | None = None) -> Callable[[ForceProblem], Callable[[int], InstanceAnswer]]:
    """min ½τᵀWτ with Γᵀτ = w and the limits as simple bounds, by ``daqp.solve``, per instance."""
    cost = np.diag(weights)

    def prepare(problem: ForceProblem) -> Callable[[int], InstanceAnswer]:
        import daqp

        n_actuators = problem.n_actuators
        linear = np.zeros(n_actuators)
        sense = np.zeros(n_actuators + problem.task_dim, dtype=np.intc)
        sense[n_actuators:] = EQUALITY

        def solve(k: int) -> InstanceAnswer:
            gamma, wrench = problem.gamma[k], problem.wrench[k]
            upper = None if problem.upper is None else problem.upper[k]
            lower = None if problem.lower is None else problem.lower[k]
            high = np.full(n_actuators, INFINITY) if upper is None else np.minimum(upper, INFINITY)
            low = np.full(n_actuators, -INFINITY) if lower is None else np.maximum(lower, -INFINITY)
            solution, _, exit_flag, info = daqp.solve(
                cost, linear, np.ascontiguousarray(gamma.T), np.concatenate((high, wrench)), np.concatenate((low, wrench)), sense
            )
            iterations = info.get("iterations", -1) if isinstance(info, dict) else -1
            if exit_flag <= 0:
                text = f"not solved (daqp exit flag {exit_flag}: {EXIT_FLAGS.get(exit_flag, 'unknown')})"
                return None, text, {"iterations": iterations}
            return solution, "solved", {"iterations": iterations}

        return solve

    return prepare


BACKEND = Backend(name="daqp", install_hint="pip install daqp", direct=direct, registered=True, cost="per-instance")
