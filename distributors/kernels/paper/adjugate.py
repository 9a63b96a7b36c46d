"""Compiled adj(Aᵀ)w for nearly singular square matrices A: the limit-form terms of eqs. (14) and (15) at d ≥ 4.

Where a primary set's Γ_S is nearly singular, the weighted averages add its term as c_S·adj(Γ_Sᵀ)w instead of
c_S·det Γ_S·u_S, since the solve of Γ_Sᵀu_S = w would lose most digits while the adjugate stays finite
(:func:`distributors.methods.paper.weighted_average._finished_sums`). numpy's reference takes adj(A) from a full SVD of A
(:func:`distributors.geometry.primary_sets.adjugate_by_svd`), about 13 µs for each 6 × 6 matrix, most of it the fixed cost of
one LAPACK call per matrix. This kernel gets the same vector from a Householder QR with column pivoting of B = Aᵀ,
B P = Q R, without ever dividing by R's last, small, pivot:

    adj(B) = adj(Pᵀ)·adj(R)·adj(Q) = det P · det Q · P·adj(R)·Qᵀ,   adj(R)y = det R · R⁻¹y,

and det R · R⁻¹y is back-substituted as z_d = (∏_{k<d} r_kk)·y_d, z_i = (det R · y_i − Σ_{k>i} r_ik z_k) / r_ii for
i < d, which divides only by the pivots ahead of the last. Column pivoting puts the small one last. Where a pivot
ahead of the last is exactly 0, B has rank ≤ d − 2 and its adjugate is exactly 0.

The adjugate is a polynomial in A's entries, so a backward-stable factorisation gives it to an absolute error of a
few eps·‖A‖^{d−1}·‖w‖, as the SVD does (held to it in ``tests/distributors/kernels/test_adjugate_kernel.py``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from distributors.core.types import Array
from distributors.kernels.warmup import read_only, warm_up


@njit(cache=True, nogil=True, inline="always")
def _pivot_column(work, start, size):
    """The column of ``work[start:, start:]`` with the largest norm (the first of equals), by index into ``work``."""
    best, best_norm = start, -1.0
    for column in range(start, size):
        total = 0.0
        for row in range(start, size):
            total += work[row, column] * work[row, column]
        if total > best_norm:
            best, best_norm = column, total
    return best


@njit(cache=True, nogil=True, inline="always")
def _reflect(work, start, size, vector):
    """Householder step ``start``: reflect column ``start`` of ``work`` onto its diagonal, applying the reflection to the
    columns after it and to ``vector``. Returns −1.0 (the reflection's determinant) or 1.0 where the column is already 0
    below and on the diagonal (no reflection)."""
    norm = 0.0
    for row in range(start, size):
        norm += work[row, start] * work[row, start]
    norm = math.sqrt(norm)
    if norm == 0.0:
        return 1.0
    head = work[start, start]
    alpha = -norm if head >= 0.0 else norm
    work[start, start] = head - alpha  # v = x − α e₁ in place; vᵀv = 2‖x‖(‖x‖ + |x₁|)
    scale = 1.0 / (norm * (norm + abs(head)))
    for column in range(start + 1, size):
        dot = 0.0
        for row in range(start, size):
            dot += work[row, start] * work[row, column]
        dot *= scale
        for row in range(start, size):
            work[row, column] -= dot * work[row, start]
    dot = 0.0
    for row in range(start, size):
        dot += work[row, start] * vector[row]
    dot *= scale
    for row in range(start, size):
        vector[row] -= dot * work[row, start]
    work[start, start] = alpha
    return -1.0


@njit(cache=True, nogil=True)
def _adjugate_transpose_times(matrices, vectors, out):
    """out[s] = adj(matrices[s]ᵀ)·vectors[s] for square matrices (S, d, d), d ≥ 2 (see the module's note)."""
    count, size, _ = matrices.shape
    work = np.empty((size, size))
    order = np.empty(size, dtype=np.int64)
    rotated = np.empty(size)
    adjugated = np.empty(size)
    for s in range(count):
        for j in range(size):
            order[j] = j
            rotated[j] = vectors[s, j]
            for k in range(size):
                work[j, k] = matrices[s, k, j]  # B = Aᵀ
        sign = 1.0
        for step in range(size - 1):
            pivot = _pivot_column(work, step, size)
            if pivot != step:
                for row in range(size):
                    work[row, step], work[row, pivot] = work[row, pivot], work[row, step]
                order[step], order[pivot] = order[pivot], order[step]
                sign = -sign
            sign *= _reflect(work, step, size, rotated)  # rotated = Qᵀw as the steps go
        head = 1.0
        for k in range(size - 1):
            head *= work[k, k]
        if head == 0.0:  # a pivot ahead of the last is 0: rank ≤ d − 2, adj(B) = 0
            for j in range(size):
                out[s, j] = 0.0
            continue
        determinant = head * work[size - 1, size - 1]
        adjugated[size - 1] = head * rotated[size - 1]
        for i in range(size - 2, -1, -1):
            total = determinant * rotated[i]
            for k in range(i + 1, size):
                total -= work[i, k] * adjugated[k]
            adjugated[i] = total / work[i, i]
        for j in range(size):
            out[s, order[j]] = sign * adjugated[j]


adjugate_transpose_times_kernel = _adjugate_transpose_times
"""The compiled kernel itself, ``(matrices (S, d, d), vectors (S, d), out (S, d))``, for other compiled code to call."""


def adjugate_transpose_times(matrices: Array, vectors: Array) -> Array:
    """adj(Aᵀ)·w for each square matrix A (S, d, d) and vector w (S, d), d ≥ 2: the numerators of the limit-form terms
    of eqs. (14) and (15) (with A = Γ_S, adj(Γ_Sᵀ)w = det Γ_S · u_S), by a pivoted QR (see the module's note).

    Equal, to rounding, to ``np.einsum('sji,sj->si', adjugate(A), w)`` with the SVD adjugate of
    :func:`distributors.geometry.primary_sets.adjugate_by_svd`.
    """
    matrices = np.ascontiguousarray(matrices, dtype=np.float64)
    vectors = np.ascontiguousarray(vectors, dtype=np.float64)
    if matrices.ndim != 3 or matrices.shape[1] != matrices.shape[2] or matrices.shape[1] < 2:
        raise ValueError(f"adjugate_transpose_times needs square matrices (S, d, d) with d >= 2; got shape {matrices.shape}")
    if vectors.shape != matrices.shape[:2]:
        raise ValueError(f"vectors must have shape {matrices.shape[:2]} to match the matrices; got {vectors.shape}")
    out = np.empty(vectors.shape)
    _adjugate_transpose_times(*read_only(matrices, vectors), out)
    return out


@warm_up
def _compile_adjugate() -> None:
    """Compile (or load) the kernel for the read-only inputs that :func:`adjugate_transpose_times` hands it."""
    adjugate_transpose_times(np.eye(4)[None], np.ones((1, 4)))
