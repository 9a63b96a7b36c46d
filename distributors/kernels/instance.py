"""Compiled helpers of the single-instance path (:mod:`distributors.single`): one Γ (r, d), one w (d,) per call.

What :meth:`~distributors.base.Distributor.distribute` does in several numpy
passes over a batch, done here in one pass over one instance:

- :func:`unit_scale_certified`: the finite test, the powers of two (a, b) of
  :func:`~distributors.verification.unit_scales` and a certificate that Γ has
  full rank far above the rank threshold (a Cholesky of ΓᵀΓ/a² − δI);
- :func:`fill_daqp` and :func:`fill_quadprog`: the unit-scale data of the
  direct backends, written into buffers the caller keeps;
- :func:`answer_checks`: τ = x·b/a, its equilibrium residuals (eq. 7) and its
  limit violations, absolute and relative.

An instance these helpers cannot certify goes back to ``distribute``, which
decides it; they never decide a status themselves.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from distributors.kernels.warmup import warm_up

RANK_MARGIN = 1e-10
"""δ of the rank certificate, relative to trace(ΓᵀΓ)/a²: ΓᵀΓ/a² − δ·trace·I positive definite proves
σ_min/σ_max ≳ 1e-5/√d, far above any rank threshold ``distribute`` uses (r·eps by default)."""

DAQP_INFINITY = 1e30
"""daqp's infinite bound (as in :mod:`distributors.backends.daqp`)."""


@njit(cache=True, nogil=True)
def _power_of_two(value):
    """:func:`~distributors.verification.power_of_two`, the same formula (1 for 0 or non-finite)."""
    if not (np.isfinite(value) and value > 0.0):
        return 1.0
    return 2.0 ** np.round(np.log2(value))


@njit(cache=True, nogil=True)
def unit_scale_certified(gamma, wrench, rcond, work):
    """(a, b) of the unit scaling, or (0, 0) when Γ, w are not finite, Γ = 0, or the rank certificate fails.

    The certificate: the Cholesky factorisation of G = ΓᵀΓ/a² − δI, δ =
    ``RANK_MARGIN``·trace, succeeds with positive pivots. Rounding in G and
    in the factorisation is below d·eps·trace, far below δ, so success proves
    λ_min(ΓᵀΓ/a²) > 0 with σ_min/σ_max well above ``rcond`` (checked too).
    ``work`` is a (d, d) buffer.
    """
    n_actuators, task_dim = gamma.shape
    largest = 0.0
    for i in range(n_actuators):
        for j in range(task_dim):
            value = gamma[i, j]
            if not np.isfinite(value):
                return 0.0, 0.0
            largest = max(largest, abs(value))
    loads = 0.0
    for j in range(task_dim):
        if not np.isfinite(wrench[j]):
            return 0.0, 0.0
        loads = max(loads, abs(wrench[j]))
    if largest == 0.0:
        return 0.0, 0.0
    gamma_scale = _power_of_two(largest)
    trace = 0.0
    for j in range(task_dim):
        for k in range(j + 1):
            total = 0.0
            for i in range(n_actuators):
                total += (gamma[i, j] / gamma_scale) * (gamma[i, k] / gamma_scale)
            work[j, k] = total
        trace += work[j, j]
    margin = max(RANK_MARGIN, 100.0 * rcond * rcond) * trace
    for j in range(task_dim):  # in-place Cholesky of the lower triangle of G − δI
        pivot = work[j, j] - margin
        for k in range(j):
            pivot -= work[j, k] * work[j, k]
        if not pivot > 0.0:
            return 0.0, 0.0
        root = np.sqrt(pivot)
        work[j, j] = root
        for i in range(j + 1, task_dim):
            total = work[i, j]
            for k in range(j):
                total -= work[i, k] * work[j, k]
            work[i, j] = total / root
    return gamma_scale, _power_of_two(loads)


@njit(cache=True, nogil=True)
def fill_daqp(gamma, wrench, lower, upper, gamma_scale, wrench_scale, transposed, high, low):
    """daqp's A = (Γ/a)ᵀ (d, r) and its bounds [min(u·a/b, ∞), w/b], [max(l·a/b, −∞), w/b] (length r + d)."""
    n_actuators, task_dim = gamma.shape
    torque_scale = wrench_scale / gamma_scale
    for i in range(n_actuators):
        for j in range(task_dim):
            transposed[j, i] = gamma[i, j] / gamma_scale
        high[i] = min(upper[i] / torque_scale, DAQP_INFINITY)
        low[i] = max(lower[i] / torque_scale, -DAQP_INFINITY)
    for j in range(task_dim):
        high[n_actuators + j] = low[n_actuators + j] = wrench[j] / wrench_scale


@njit(cache=True, nogil=True)
def fill_quadprog(gamma, wrench, lower, upper, lower_index, upper_index, gamma_scale, wrench_scale, constraints, rhs):
    """quadprog's C = [Γ/a, …] (its first d columns; the limit block stays) and b = [w/b, l·a/b, −u·a/b]."""
    n_actuators, task_dim = gamma.shape
    torque_scale = wrench_scale / gamma_scale
    for i in range(n_actuators):
        for j in range(task_dim):
            constraints[i, j] = gamma[i, j] / gamma_scale
    for j in range(task_dim):
        rhs[j] = wrench[j] / wrench_scale
    offset = task_dim
    for i in lower_index:
        rhs[offset] = lower[i] / torque_scale
        offset += 1
    for i in upper_index:
        rhs[offset] = -(upper[i] / torque_scale)
        offset += 1


@njit(cache=True, nogil=True)
def answer_checks(gamma, wrench, lower, upper, answer, torque_scale, torques, numbers):
    """τ = answer·``torque_scale`` into ``torques``; ``numbers`` ← (finite, residual, relative, violation, relative violation).

    The residuals are those of :func:`~distributors.residuals.equilibrium_residuals`
    (‖Γᵀτ − w‖∞ and its ratio to ‖w‖∞ + maxⱼ Σᵢ |Γᵢⱼτᵢ|), the violations those of
    :func:`~distributors.residuals.limit_violations` and
    :func:`~distributors.verification.relative_limit_violations` (each bound over max(1, |bound|)).
    """
    n_actuators, task_dim = gamma.shape
    finite = True
    violation = 0.0
    relative_violation = 0.0
    for i in range(n_actuators):
        t = answer[i] * torque_scale
        torques[i] = t
        finite = finite and np.isfinite(t)
        if np.isfinite(lower[i]):
            violation = max(violation, lower[i] - t)
            relative_violation = max(relative_violation, (lower[i] - t) / max(1.0, abs(lower[i])))
        if np.isfinite(upper[i]):
            violation = max(violation, t - upper[i])
            relative_violation = max(relative_violation, (t - upper[i]) / max(1.0, abs(upper[i])))
    residual = 0.0
    size_w = 0.0
    size_t = 0.0
    for j in range(task_dim):
        balanced = 0.0
        size = 0.0
        for i in range(n_actuators):
            balanced += gamma[i, j] * torques[i]
            size += abs(gamma[i, j] * torques[i])
        residual = max(residual, abs(balanced - wrench[j]))
        size_w = max(size_w, abs(wrench[j]))
        size_t = max(size_t, size)
    scale = size_w + size_t
    numbers[0] = 1.0 if finite else 0.0
    numbers[1] = residual
    numbers[2] = residual / scale if scale > 0.0 else residual
    numbers[3] = violation
    numbers[4] = relative_violation


@njit(cache=True, nogil=True)
def closed_form_checks(torques, status, relative, lower, upper, rtol):
    """The checks ``distribute`` makes of a d = 2 kernel's answer (τ (1, r)): −1 unless the status is OK, τ is finite and
    the relative residual is at most ``rtol``; else the limit violation of :func:`~distributors.residuals.limit_violations`."""
    if status[0] != 0 or not relative[0] <= rtol:
        return -1.0
    violation = 0.0
    for i in range(torques.shape[1]):
        t = torques[0, i]
        if not np.isfinite(t):
            return -1.0
        violation = max(violation, lower[i] - t, t - upper[i])
    return violation


@warm_up
def _compile_instance() -> None:
    for task_dim in (2, 3):
        n_actuators = task_dim + 1
        gamma = np.vstack((np.eye(task_dim), np.ones((1, task_dim))))
        wrench = np.arange(1.0, task_dim + 1.0)
        lower, upper = np.full(n_actuators, -5.0), np.full(n_actuators, 5.0)
        a, b = unit_scale_certified(gamma, wrench, 1e-15, np.empty((task_dim, task_dim)))
        fill_daqp(
            gamma,
            wrench,
            lower,
            upper,
            a,
            b,
            np.empty((task_dim, n_actuators)),
            np.empty(n_actuators + task_dim),
            np.empty(n_actuators + task_dim),
        )
        index = np.arange(n_actuators)
        constraints = np.empty((n_actuators, task_dim + 2 * n_actuators))
        fill_quadprog(gamma, wrench, lower, upper, index, index, a, b, constraints, np.empty(task_dim + 2 * n_actuators))
        answer_checks(gamma, wrench, lower, upper, np.ones(n_actuators), b / a, np.empty(n_actuators), np.empty(5))
        closed_form_checks(np.ones((1, n_actuators)), np.zeros(1, dtype=np.int8), np.zeros(1), lower, upper, 1e-9)
