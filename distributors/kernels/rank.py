"""The compiled rank certificate of any d: per instance, whether a Cholesky factorisation of ΓᵀΓ/a² − δ·trace·I
succeeds (see :func:`~distributors.kernels.instance.unit_scale_certified`).

It proves σ_min/σ_max far above the rank threshold, so the rank screen of ``distribute``
(:func:`distributors.checks.rank.full_rank_mask`) needs an SVD only for the instances it does not certify.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from distributors.kernels.instance import unit_scale_certified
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


@warm_up
def _compile_rank() -> None:
    gamma = np.array([[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]]])
    for data in (gamma, *read_only(gamma)):
        certified_full_rank(data, 1e-15)
