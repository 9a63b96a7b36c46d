"""Compiled eq. (14) with ρ = μᵖ for any (r, d): an LU of every Γ_Sᵀ, instance by instance."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from distributors.kernels.linear_algebra import _back_substitute, _eliminate
from distributors.kernels.warmup import read_only, warm_up
from distributors.problem import Array


@njit(cache=True, nogil=True)
def _mu_average_any(gamma, wrench, sets, power, set_rcond, torques, weights, flagged):  # noqa: C901
    """Eq. (14) with ρ = μᵖ for any (r, d), one instance at a time: an LU of every Γ_Sᵀ gives det Γ_S and u_S.

    As in the numpy path, Γ is first divided by max|Γ| (τ scales back), and a
    set whose Hadamard ratio |det Γ_S| / ∏ₖ‖rowₖ Γ_S‖ is at most ``set_rcond``
    would lose digits in the solve; such an instance is ``flagged`` and left
    to the numpy path, which evaluates those sets in limit form.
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
            weights[n, c] = rho
            total += rho
            for k in range(task_dim):
                accumulated[sets[c, k]] += rho * solution[k]
        if flagged[n]:
            continue
        for i in range(n_actuators):
            torques[n, i] = accumulated[i] / total / scale
        for c in range(n_sets):
            weights[n, c] /= total


def mu_average_any(
    gamma: Array, wrench: Array, sets: np.ndarray, power: float, set_rcond: float
) -> tuple[Array, Array, np.ndarray]:
    """τ and the normalised weights of eq. (14), ρ = μᵖ, any (r, d); ``flagged`` instances need the numpy path."""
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
