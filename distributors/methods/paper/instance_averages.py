"""The prepared calls' fast paths of the weighted averages at any d (eqs. 14 and 15), one instance per call.

:meth:`WeightedAverage.prepare <distributors.methods.paper.weighted_average.WeightedAverage>` and its eq. (15)
twins build these; each runs the method's compiled kernels on one instance with buffers kept between calls, then
the checks of ``distribute``, and returns None (``distribute`` decides) for whatever it cannot certify.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from distributors.core.distribution import Status
from distributors.core.problem import Array
from distributors.geometry.primary_sets import set_rconds
from distributors.kernels import instance as instance_kernels
from distributors.kernels.paper.instance_sets import r_average_passes
from distributors.kernels.paper.mu_any import ADJUGATE_PRINTED, MU_WEIGHTS, mu_average_passes
from distributors.prepared.call import FastPath, InstanceLimits, InstanceResult


def mu_average_any_d(
    sets: np.ndarray,
    labels: list[str],
    power: float,
    set_rcond: float,
    rcond: float,
    limits: InstanceLimits,
    rtol: float,
    mode: int = 0,
    complete: Any = None,
) -> FastPath:
    """The fast path of eq. (14), ρ = μᵖ, or of eq. (15) (``mode``: ``ADJUGATE_SIGNED``, ``ADJUGATE_PRINTED`` of
    :mod:`distributors.kernels.paper.mu_any`), for any d (:func:`~distributors.kernels.paper.mu_any.mu_average_passes`).

    ``info`` holds what ``distribute`` gives: the set labels and the normalised weights (eq. 14), or the signs of
    det Γ_S (eq. 15; all +1 as printed). With ``complete`` (:func:`limit_form_completion`, eq. 14 at d ≥ 3), τ
    and the weights are those of ``distribute``'s compiled path, nearly singular sets included, before the same
    checks; without it the fused kernel answers, and an instance with a nearly singular set goes to ``distribute``.
    """
    n_actuators = limits.lower.size
    numbers, torques, weights = np.empty(6), np.empty((1, n_actuators)), np.empty((1, sets.shape[0]))
    lower, upper = limits.lower, limits.upper

    def fast(gamma: Array, wrench: Array) -> InstanceResult | None:
        if complete is not None:  # the compiled path of distribute itself, limit form included
            completed = complete(gamma, wrench)
            if completed is None:
                return None
            torques[0], weights[0] = completed
            instance_kernels.answer_checks(gamma, wrench, lower, upper, torques[0], 1.0, torques[0], numbers)
            if not (numbers[0] == 1.0 and numbers[2] <= rtol):
                return None
        elif not mu_average_passes(
            gamma, wrench, sets, power, set_rcond, mode, rcond, lower, upper, rtol, torques, weights, numbers
        ):
            return None
        _, residual, relative, violation, _, _ = numbers.tolist()
        if mode == MU_WEIGHTS:
            info = {"primary_sets": labels, "weights": weights[0].copy()}
        elif mode == ADJUGATE_PRINTED:
            info = {"primary_sets": labels, "det_signs": np.ones(sets.shape[0], dtype=np.int8)}
        else:
            info = {"primary_sets": labels, "det_signs": np.sign(weights[0]).astype(np.int8)}
        return InstanceResult(torques[0].copy(), Status.OK, residual, relative, violation, info=info)

    return fast


def r_average_any_d(
    sets: np.ndarray, labels: list[str], power: float, set_rcond: float, rcond: float, limits: InstanceLimits, rtol: float
) -> FastPath:
    """The fast path of eq. (14) with ρ = r_Sᵖ for any d: the compiled singular values of every set (one batched call),
    then the LU solves and checks of :func:`~distributors.kernels.paper.instance_sets.r_average_passes`."""
    n_actuators = limits.lower.size
    numbers, torques, weights = np.empty(6), np.empty(n_actuators), np.empty(sets.shape[0])
    lower, upper = limits.lower, limits.upper

    def fast(gamma: Array, wrench: Array) -> InstanceResult | None:
        rconds = set_rconds(gamma, sets)
        if rconds is None:
            return None
        if not r_average_passes(
            gamma, wrench, sets, rconds, power, set_rcond, rcond, lower, upper, rtol, torques, weights, numbers
        ):
            return None
        _, residual, relative, violation, _, _ = numbers.tolist()
        return InstanceResult(
            torques.copy(), Status.OK, residual, relative, violation, info={"primary_sets": labels, "weights": weights.copy()}
        )

    return fast
