"""Compiled minimum norm τ = W⁻¹Γ(ΓᵀW⁻¹Γ)⁻¹w for any d: one instance (the prepared call) and a flat batch.

Both factor the d × d normal matrix by Cholesky, with one step of iterative refinement by the same factor, after
the rank certificate (:func:`~distributors.kernels.instance.unit_scale_certified`) has proven Γ well conditioned;
they then make the checks of ``distribute`` (finite τ, the relative residual of eq. 7) and leave undecided whatever
``distribute`` should decide instead.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from distributors.kernels.instance import answer_checks, unit_scale_certified
from distributors.kernels.linear_algebra import cholesky_in_place, cholesky_substitute
from distributors.kernels.warmup import EVERYTHING, Scope, kernel_inputs, read_only, warm_up

MIN_NORM_RCOND = 1e-4
"""The rank certificate the normal equations ask for: with ΓᵀΓ/a² − 1e-6·trace·I positive definite, cond(Γ) stays
below about 10³·√d, so the squared condition of the normal matrix costs at most about 12 of the 16 digits (and the
refinement step wins most back)."""


def min_norm_scratch(task_dim: int) -> tuple[np.ndarray, np.ndarray]:
    """The scratch buffers :func:`min_norm_passes` works in: three (d, d) matrices and four d-vectors (separate rows,
    so that no call reshapes a buffer: a reshape cost a (6, 3) instance a fifth of its time)."""
    return np.empty((3, task_dim, task_dim)), np.empty((4, task_dim))


@njit(cache=True, nogil=True, inline="always")
def _min_norm_instance(gamma, wrench, inverse_weights, lower, upper, rtol, torques, numbers, matrices, vectors):
    """:func:`min_norm_passes`, inlined where a batch loop calls it (a call per instance cost a tenth of its time)."""
    n_actuators, task_dim = gamma.shape
    work, normal, factor = matrices[0], matrices[1], matrices[2]
    load, multipliers, correction, residual = vectors[0], vectors[1], vectors[2], vectors[3]
    gamma_scale, _ = unit_scale_certified(gamma, wrench, MIN_NORM_RCOND, work)
    if gamma_scale == 0.0:
        return False
    inverse_scale = 1.0 / gamma_scale  # a power of two: exact
    for j in range(task_dim):
        for k in range(j + 1):
            total = 0.0
            for i in range(n_actuators):
                total += gamma[i, j] * inverse_weights[i] * gamma[i, k]
            normal[j, k] = normal[k, j] = total * inverse_scale * inverse_scale
        load[j] = wrench[j] * inverse_scale
    factor[:, :] = normal
    if not cholesky_in_place(factor, task_dim, 0.0):
        return False
    cholesky_substitute(factor, load, multipliers)
    for j in range(task_dim):  # one step of refinement: (ΓᵀW⁻¹Γ)δ = w/a − (ΓᵀW⁻¹Γ)y, by the same factor
        total = load[j]
        for k in range(task_dim):
            total -= normal[j, k] * multipliers[k]
        residual[j] = total
    cholesky_substitute(factor, residual, correction)
    for j in range(task_dim):
        multipliers[j] += correction[j]
    for i in range(n_actuators):
        total = 0.0
        for j in range(task_dim):
            total += gamma[i, j] * multipliers[j]
        torques[i] = inverse_weights[i] * total * inverse_scale
    answer_checks(gamma, wrench, lower, upper, torques, 1.0, torques, numbers)
    return numbers[0] == 1.0 and numbers[2] <= rtol


@njit(cache=True, nogil=True)
def min_norm_passes(gamma, wrench, inverse_weights, lower, upper, rtol, torques, numbers, matrices, vectors):
    """The minimum-norm τ of one instance into ``torques`` (r,), ``numbers`` as in
    :func:`~distributors.kernels.instance.answer_checks`; False where ``distribute`` should decide. ``matrices`` and
    ``vectors`` are :func:`min_norm_scratch` (no allocation per call)."""
    return _min_norm_instance(gamma, wrench, inverse_weights, lower, upper, rtol, torques, numbers, matrices, vectors)


@njit(cache=True, nogil=True)
def _min_norm_batch(gamma, wrench, inverse_weights, rtol, torques, decided, residual, relative):
    count, n_actuators, _ = gamma.shape
    lower = np.full(n_actuators, -np.inf)
    upper = np.full(n_actuators, np.inf)
    task_dim = gamma.shape[2]
    numbers = np.empty(6)
    matrices, vectors = np.empty((3, task_dim, task_dim)), np.empty((4, task_dim))  # min_norm_scratch(d)
    for n in range(count):
        decided[n] = _min_norm_instance(
            gamma[n], wrench[n], inverse_weights, lower, upper, rtol, torques[n], numbers, matrices, vectors
        )
        residual[n] = numbers[1]
        relative[n] = numbers[2]


def min_norm_batch(gamma: np.ndarray, wrench: np.ndarray, inverse_weights: np.ndarray, rtol: float):
    """τ (N, r), decided (N,), residual and relative residual of the minimum-norm closed form for a flat batch of any
    d; undecided instances (not finite, not certified as well conditioned, a check that fails) are the caller's."""
    gamma, wrench = kernel_inputs(gamma, wrench)
    count, n_actuators = gamma.shape[:2]
    torques = np.empty((count, n_actuators))
    decided = np.empty(count, dtype=np.bool_)
    residual, relative = np.empty(count), np.empty(count)
    _min_norm_batch(
        gamma, wrench, np.ascontiguousarray(inverse_weights, dtype=np.float64), float(rtol), torques, decided, residual, relative
    )
    return torques, decided, residual, relative


@warm_up
def _compile_min_norm_any(scope: Scope = EVERYTHING) -> None:
    gamma = np.array([[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]]])
    wrench = np.array([[1.0, 2.0, 3.0]])
    for data in ((gamma, wrench), read_only(gamma, wrench)):
        min_norm_batch(*data, np.ones(4), 1e-9)
    if not scope.prepared_calls:
        return
    lower, upper = read_only(np.full(4, -5.0), np.full(4, 5.0))
    min_norm_passes(gamma[0], wrench[0], np.ones(4), lower, upper, 1e-9, np.empty(4), np.empty(6), *min_norm_scratch(3))
