"""Compiled eq. (14) with ρ = μᵖ for any (r, d): an LU of every Γ_Sᵀ, instance by instance."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from distributors.kernels.linear_algebra import _back_substitute, _eliminate
from distributors.kernels.warmup import read_only, warm_up
from distributors.problem import Array

MU_WEIGHTS, ADJUGATE_SIGNED, ADJUGATE_PRINTED = 0, 1, 2
"""What :func:`_mu_average_any` sums: ρ_S u_S with ``weights`` = ρ_S/Σρ (eq. 14); sign(det)·adj(Γ_Sᵀ)w = |det| u_S
(eq. 15 with the sign kept) or adj(Γ_Sᵀ)w = det·u_S (eq. 15 as printed), both over Σ μ_S, with ``weights`` =
det Γ_S/Σ μ_S (their signs are the sets' det signs)."""


@njit(cache=True, nogil=True)
def _mu_average_any(gamma, wrench, sets, power, set_rcond, mode, torques, weights, flagged):  # noqa: C901
    """Eq. (14) with ρ = μᵖ, or eq. (15) (``mode``), for any (r, d), one instance at a time: an LU of every Γ_Sᵀ
    gives det Γ_S and u_S, and adj(Γ_Sᵀ)w = det Γ_S · u_S.

    As in the numpy path, Γ is first divided by max|Γ| (τ scales back), and a
    set whose Hadamard ratio |det Γ_S| / ∏ₖ‖rowₖ Γ_S‖ is at most ``set_rcond``
    would lose digits in the solve; such an instance is ``flagged`` and left
    to the numpy path, which evaluates those sets in limit form (or by their adjugates).
    """
    count, n_actuators, task_dim = gamma.shape
    n_sets = sets.shape[0]
    matrix = np.empty((task_dim, task_dim))
    vector = np.empty(task_dim)
    solution = np.empty(task_dim)
    accumulated = np.empty(n_actuators)
    for n in range(count):
        flagged[n] = False
        scale = 0.0
        for i in range(n_actuators):
            for j in range(task_dim):
                scale = max(scale, abs(gamma[n, i, j]))
        if scale == 0.0:
            scale = 1.0
        for i in range(n_actuators):
            accumulated[i] = 0.0
        total = 0.0
        for c in range(n_sets):
            norms = 1.0
            for k in range(task_dim):
                row = 0.0
                for j in range(task_dim):
                    value = gamma[n, sets[c, k], j] / scale
                    matrix[j, k] = value  # Γ_Sᵀ
                    row += value * value
                norms *= math.sqrt(row)
                vector[k] = wrench[n, k]
            det = _eliminate(matrix, vector)  # an LU of Γ_Sᵀ, applied to w as it goes
            hadamard = abs(det) / norms if norms > 0.0 else 0.0
            if not hadamard > set_rcond:
                flagged[n] = True
                break
            _back_substitute(matrix, vector, solution)
            size = abs(det)
            rho = size if power == 1.0 else (size * size if power == 2.0 else size**power)
            weights[n, c] = rho if mode == MU_WEIGHTS else det
            total += rho
            factor = det if mode == ADJUGATE_PRINTED else rho
            for k in range(task_dim):
                accumulated[sets[c, k]] += factor * solution[k]
        if flagged[n]:
            continue
        for i in range(n_actuators):
            torques[n, i] = accumulated[i] / total / scale
        for c in range(n_sets):
            weights[n, c] /= total


def mu_average_any(
    gamma: Array, wrench: Array, sets: np.ndarray, power: float, set_rcond: float, mode: int = MU_WEIGHTS
) -> tuple[Array, Array, np.ndarray]:
    """τ and the normalised weights of eq. (14), ρ = μᵖ (or of eq. 15, ``mode``), any (r, d); ``flagged`` instances
    need the numpy path."""
    gamma = np.ascontiguousarray(gamma, dtype=np.float64)
    count, n_actuators = gamma.shape[:2]
    torques = np.empty((count, n_actuators))
    weights = np.empty((count, sets.shape[0]))
    flagged = np.empty(count, dtype=np.bool_)
    _mu_average_any(
        gamma,
        np.ascontiguousarray(wrench, dtype=np.float64),
        np.ascontiguousarray(sets, dtype=np.int64),
        float(power),
        float(set_rcond),
        int(mode),
        torques,
        weights,
        flagged,
    )
    return torques, weights, flagged


@warm_up
def _compile_mu_any() -> None:
    gamma = np.array([[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]]])
    wrench = np.array([[1.0, 2.0, 3.0]])
    sets = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]], dtype=np.int64)
    for example, load, members in ((gamma, wrench, sets), (*read_only(gamma, wrench), sets), (gamma, wrench, *read_only(sets))):
        for power in (1.0, 2.0, 3.0):
            mu_average_any(example, load, members, power, 1e-8)
        for mode in (ADJUGATE_SIGNED, ADJUGATE_PRINTED):
            mu_average_any(example, load, members, 1.0, 1e-8, mode)
