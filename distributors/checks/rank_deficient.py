"""Rank-deficient Γ: solve Γᵀτ = w in the range of Γᵀ, when w lies there.

When rank Γ = k < d, eq. (7) has solutions only for w in the range of Γᵀ,
span(V_k) for Γ = U S Vᵀ. There it is the same as the k equations

    (U_k S_k)ᵀ τ = V_kᵀ w,

a full-rank problem with the same τ, the same limits and the same
objective, which a method that does not need the primary sets (the minimum
norm, the QPs, the LP) solves as it solves any other. An instance whose w
has a part outside the range stays ``SINGULAR``: no τ balances it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from distributors.core.distribution import Status, blank_texts
from distributors.core.problem import Array, ForceProblem

RANGE_RTOL = 1e-10
"""w is in the range of Γᵀ when its part outside it is at most this × ‖w‖∞ (the final equilibrium check still holds
every answer to the method's own tolerance)."""

NO_BALANCE = "rank of gamma is below d, and w has a part outside the range of gammaᵀ: no τ balances it"


def solve_reduced(
    distributor: Any, problem: ForceProblem, rcond: float | None
) -> tuple[Array, npt.NDArray[np.int8], npt.NDArray[np.object_]]:
    """τ, status and messages of rank-deficient instances, each solved in the range of its Γᵀ by ``distributor``."""
    count, n_actuators, task_dim = problem.gamma.shape
    torques = np.full((count, n_actuators), np.nan)
    status = np.full(count, Status.SINGULAR, dtype=np.int8)
    messages = blank_texts(count)
    messages.fill(NO_BALANCE)
    with np.errstate(all="ignore"):
        left, values, right = np.linalg.svd(problem.gamma, full_matrices=False)
    threshold = (rcond if rcond is not None else max(n_actuators, task_dim) * np.finfo(float).eps) * values[:, :1]
    rank = np.count_nonzero(values > threshold, axis=1)
    for k in range(1, task_dim):
        group = np.flatnonzero(rank == k)
        if group.size == 0:
            continue
        basis = right[group, :k, :]  # rows span the range of Γᵀ
        coordinates = np.einsum("nkd,nd->nk", basis, problem.wrench[group])
        outside = problem.wrench[group] - np.einsum("nkd,nk->nd", basis, coordinates)
        size = np.abs(problem.wrench[group]).max(axis=1)
        inside = np.abs(outside).max(axis=1) <= RANGE_RTOL * np.maximum(size, np.finfo(float).tiny)
        members = group[inside]
        if members.size == 0:
            continue
        reduced_gamma = left[members, :, :k] * values[members, None, :k]
        lower = None if problem.lower is None else problem.lower[members]
        upper = None if problem.upper is None else problem.upper[members]
        result = distributor.distribute(reduced_gamma, coordinates[inside], lower, upper)
        torques[members] = result.torques
        status[members] = result.status
        messages[members] = result.messages
    return torques, status, messages
