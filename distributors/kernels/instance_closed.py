"""Compiled closed forms of one instance for any d (the single-instance path, :mod:`distributors.single`).

- :func:`min_norm_passes`: τ = W⁻¹Γ(ΓᵀW⁻¹Γ)⁻¹w by a Cholesky factorisation of
  the d × d normal matrix, with one step of iterative refinement by the same factor;
- :func:`mu_average_passes`: eq. (14) with ρ = μᵖ, or eq. (15), through the LU
  kernel of :mod:`distributors.kernels.mu_any`.

Both first certify the rank (:func:`~distributors.kernels.instance.unit_scale_certified`)
and then make the checks of ``distribute`` (finite τ, the relative residual
of eq. 7) and compute the limit violation; they return False whenever
``distribute`` should decide instead.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from distributors.kernels.instance import answer_checks, unit_scale_certified
from distributors.kernels.linear_algebra import _cholesky_in_place, _cholesky_substitute
from distributors.kernels.mu_any import _mu_average_any
from distributors.kernels.warmup import read_only, warm_up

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
    if not _cholesky_in_place(factor, task_dim, 0.0):
        return False
    _cholesky_substitute(factor, load, multipliers)
    for j in range(task_dim):  # one step of refinement: (ΓᵀW⁻¹Γ)δ = w/a − (ΓᵀW⁻¹Γ)y, by the same factor
        total = load[j]
        for k in range(task_dim):
            total -= normal[j, k] * multipliers[k]
        residual[j] = total
    _cholesky_substitute(factor, residual, correction)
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
def mu_average_passes(gamma, wrench, sets, power, set_rcond, mode, rcond, lower, upper, rtol, torques, weights, numbers):
    """Eq. (14), ρ = μᵖ, or eq. (15) (``mode``, as in :func:`~distributors.kernels.mu_any._mu_average_sets`), of one
    instance into ``torques`` (1, r) and ``weights`` (1, C); False where ``distribute`` should decide (the rank not
    certified, a set in limit form, a check that fails)."""
    n_actuators, task_dim = gamma.shape
    work = np.empty((task_dim, task_dim))
    gamma_scale, _ = unit_scale_certified(gamma, wrench, rcond, work)
    if gamma_scale == 0.0:
        return False
    flagged = np.empty(1, dtype=np.bool_)
    _mu_average_any(
        gamma.reshape((1, n_actuators, task_dim)),
        wrench.reshape((1, task_dim)),
        sets,
        power,
        set_rcond,
        mode,
        torques,
        weights,
        flagged,
    )
    if flagged[0]:
        return False
    answer_checks(gamma, wrench, lower, upper, torques[0], 1.0, torques[0], numbers)
    return numbers[0] == 1.0 and numbers[2] <= rtol


@warm_up
def _compile_instance_closed() -> None:
    gamma = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]])
    wrench = np.array([1.0, 2.0, 3.0])
    lower, upper = read_only(np.full(4, -5.0), np.full(4, 5.0))
    numbers = np.empty(6)
    min_norm_passes(gamma, wrench, np.ones(4), lower, upper, 1e-9, np.empty(4), numbers, *min_norm_scratch(3))
    sets = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]], dtype=np.int64)
    mu_average_passes(gamma, wrench, sets, 1.0, 1e-8, 0, 1e-15, lower, upper, 1e-9, np.empty((1, 4)), np.empty((1, 4)), numbers)
