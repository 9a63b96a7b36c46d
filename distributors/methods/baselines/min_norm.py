"""Minimum-norm force distribution: the pseudo-inverse baseline."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from distributors.core.capabilities import Guarantees, Performance
from distributors.core.distribution import Status
from distributors.core.distributor import Capabilities, Distributor, SolveOutput
from distributors.core.problem import ForceProblem
from distributors.core.types import Array
from distributors.kernels import validated_kernel
from distributors.kernels.baselines import min_norm_d2
from distributors.kernels.baselines.min_norm_any import min_norm_batch, min_norm_passes, min_norm_scratch
from distributors.prepared.call import FastPath, InstanceLimits, InstanceResult


class MinimumNorm(Distributor):
    """Minimum weighted 2-norm torques: min ½ τᵀWτ subject to Γᵀτ = w (eq. 7).

    τ = W^{-1/2} (Γᵀ W^{-1/2})⁺ w, with W = diag(weights), computed for the
    whole batch at once through batched pseudo-inverses. With W = I it equals
    the μ²-weighted average of eq. (14) (Cauchy–Binet). Registered as
    ``min-norm``. Torque limits are not honoured; violations are reported.

    Parameters
    ----------
    weights : sequence of float, optional
        Positive diagonal of W, one per actuator. Default: all ones.
    rcond : float, optional
        Rank threshold of Γ (see :class:`Distributor`).
    """

    capabilities = Capabilities(
        guarantees=Guarantees(
            lower_bound_of="norm2",
            solves_rank_deficient=True,
            balances_wrench=True,
            deterministic=True,
            unique_solution=True,
            complete=True,
        ),
        performance=Performance(closed_form=True, cost="batch"),
        family="baseline",
    )

    def __init__(self, weights: Sequence[float] | None = None, *, kernel: str = "auto", rcond: float | None = None) -> None:
        super().__init__(rcond=rcond)
        self.kernel = validated_kernel(kernel)
        if weights is not None:
            weights = tuple(float(x) for x in weights)
            if not all(np.isfinite(x) and x > 0 for x in weights):
                raise ValueError(f"weights must be finite and positive; got {weights!r}")
        self.weights = weights

    def force_form_power(self) -> float | None:
        """2 with W = I: min-norm is then eq. (14) with ρ = μ² (Cauchy–Binet); None for other weights."""
        return 2.0 if self.weights is None else None

    def _has_kernel(self, task_dim: int) -> bool:
        return self.kernel != "generic" and task_dim == 2 and self.weights is None

    def _compiled(self, problem: ForceProblem):
        """d = 2: the compiled kernel. d ≥ 3: the normal equations in compiled code, their Cholesky factor shared by
        the rank certificate and the solve; what it does not certify goes the numpy way (pseudo-inverses)."""
        if self._has_kernel(problem.task_dim):
            return min_norm_d2.compiled_min_norm(problem, rcond=self.rcond)
        if self.kernel == "generic" or problem.task_dim == 2 or not self._weights_fit(problem.n_actuators):
            return None
        inverse = 1.0 / self._weight_array(problem.n_actuators)
        torques, decided, residual, relative = min_norm_batch(
            problem.gamma, problem.wrench, inverse, self.capabilities.equilibrium_rtol
        )
        return self._with_deferred(problem, torques, decided, residual, relative)

    def _weights_fit(self, n_actuators: int) -> bool:
        return self.weights is None or len(self.weights) == n_actuators

    def _weight_array(self, n_actuators: int) -> np.ndarray:
        return np.ones(n_actuators) if self.weights is None else np.asarray(self.weights, dtype=np.float64)

    def _instance_fast(self, n_actuators: int, task_dim: int, limits: Any):
        """One instance per call (:meth:`prepare`): the d = 2 kernel, else a compiled Cholesky solve for any d."""
        if self._has_kernel(task_dim) or self.kernel == "generic":
            return super()._instance_fast(n_actuators, task_dim, limits)
        if not self._weights_fit(n_actuators):
            return None  # distribute raises the error that names the count
        return min_norm_any(1.0 / self._weight_array(n_actuators), task_dim, limits, self.capabilities.equilibrium_rtol)

    def _instance_kernel(self, n_actuators: int, task_dim: int):
        return min_norm_d2.instance_kernel(n_actuators, rcond=self.rcond) if self._has_kernel(task_dim) else None

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        if self.weights is None:
            inverse_root = np.ones(problem.n_actuators)
        else:
            if len(self.weights) != problem.n_actuators:
                raise ValueError(f"weights has {len(self.weights)} entries for r = {problem.n_actuators} actuators")
            inverse_root = 1.0 / np.sqrt(np.asarray(self.weights))
        scaled_transpose = np.swapaxes(problem.gamma, 1, 2) * inverse_root[None, None, :]
        pseudo_inverse = np.linalg.pinv(scaled_transpose)
        torques = inverse_root[None, :] * np.einsum("nrd,nd->nr", pseudo_inverse, problem.wrench)
        return SolveOutput(torques=torques)


def min_norm_any(inverse_weights: Array, task_dim: int, limits: InstanceLimits, rtol: float) -> FastPath:
    """The prepared call's fast path of the minimum norm for any d (the compiled Cholesky solve and checks of
    :func:`~distributors.kernels.baselines.min_norm_any.min_norm_passes`)."""
    numbers, torques = np.empty(6), np.empty(inverse_weights.size)
    lower, upper = limits.lower, limits.upper
    matrices, vectors = min_norm_scratch(task_dim)

    def fast(gamma: Array, wrench: Array) -> InstanceResult | None:
        if not min_norm_passes(gamma, wrench, inverse_weights, lower, upper, rtol, torques, numbers, matrices, vectors):
            return None
        _, residual, relative, violation, _, _ = numbers.tolist()
        return InstanceResult(torques.copy(), Status.OK, residual, relative, violation)

    return fast
