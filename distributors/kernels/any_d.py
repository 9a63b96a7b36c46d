"""Compiled batch passes for any d ≥ 3: the rank certificate, and the minimum-norm solve that shares its factorisation.

- :func:`certified_full_rank`: per instance, whether a Cholesky factorisation of
  ΓᵀΓ/a² − δ·trace·I succeeds (see :func:`~distributors.kernels.instance.unit_scale_certified`):
  it proves σ_min/σ_max far above the rank threshold, so the rank screen of
  ``distribute`` needs an SVD only for the instances it does not certify;
- :func:`min_norm_batch`: τ = W⁻¹Γ(ΓᵀW⁻¹Γ)⁻¹w by the Cholesky factor of the same
  normal matrix (with one refinement step) and its residuals, for the
  instances whose factorisation certifies them; the others are left undecided.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from distributors.kernels.instance import unit_scale_certified
from distributors.kernels.instance_closed import _min_norm_instance
from distributors.kernels.warmup import kernel_inputs, read_only, warm_up


@njit(cache=True, nogil=True)
def _certify(gamma, rcond, certified):
    count, _, task_dim = gamma.shape
    work = np.empty((task_dim, task_dim))
    ones = np.ones(task_dim)
    for n in range(count):
        certified[n] = unit_scale_certified(gamma[n], ones, rcond, work)[0] != 0.0


def certified_full_rank(gamma: np.ndarray, rcond: float) -> np.ndarray:
    """Per instance of Γ (N, r, d), whether the Cholesky certificate proves rank d with σ_min/σ_max ≫ ``rcond``
    (False never means rank-deficient: only that an SVD must decide)."""
    certified = np.empty(gamma.shape[0], dtype=np.bool_)
    _certify(*kernel_inputs(gamma), float(rcond), certified)
    return certified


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
def _compile_any_d() -> None:
    gamma = np.array([[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]]])
    wrench = np.array([[1.0, 2.0, 3.0]])
    for data in ((gamma, wrench), read_only(gamma, wrench)):
        certified_full_rank(data[0], 1e-15)
        min_norm_batch(*data, np.ones(4), 1e-9)
