"""Compiled singular values of many small square matrices: the σ_k of every Γ_S, for r_S = σ_min/σ_max (eq. 10).

LAPACK's batched SVD (``np.linalg.svd(..., compute_uv=False)``) costs about 1 µs for each 3 × 3 matrix, most of it
the fixed cost of a call per matrix, and it was 90 % of the r weights' time at d ≥ 3. This is the one-sided
(Hestenes) Jacobi method, compiled for each size d: rotate pairs of columns of A/max|A| until every pair is
orthogonal to working precision; the column norms are then the singular values. It is the most accurate method for
small σ (each σ has a small *relative* error where the matrix's columns are well scaled), and it needs 3–6 sweeps.

A column whose squared norm falls below eps² times the matrix's squared Frobenius norm is rounding noise (the
matrix is exactly singular to working precision): it is no longer rotated, so that exactly singular sets, which
are common in point-contact grasps, take as few sweeps as the others and their σ_min stays at rounding level
(about eps·σ_max, as with LAPACK) instead of being driven towards underflow.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from distributors.core.types import Array
from distributors.kernels.warmup import kernel_cache, read_only, warm_up

MAX_SWEEPS = 60
"""Sweeps at most; 3–6 are typical (quadratic convergence), the cap only bounds a pathological input."""

_EPS = float(np.finfo(np.float64).eps)


LANES = 64
"""Matrices rotated side by side: each rotation of a pair of columns is one loop over the lanes, which the compiler
turns into vector instructions (a rotation's chain of a division and two square roots is latency-bound for one
matrix alone; one loop that finds the rotation and applies it is 1.7× faster at 6 × 6 than two loops). A lane
whose pair is already orthogonal gets the rotation (c, s) = (1, 0), which leaves its columns and norms unchanged to
the bit; the block sweeps until no lane rotates, so every matrix's σ are those of rotating it alone."""


@njit(cache=True, nogil=True, inline="always")
def _load_lanes(gamma, sets, start, here, columns, norms, largest, probe, negligible):
    """Matrices start … start + here − 1 into the lanes, matrix m being Γ_S = rows ``sets[m % C]`` of
    ``gamma[m // C]``: their columns divided by max|A| (a zero matrix in place of a non-finite or zero one, which
    never rotates), squared column norms, max|A|, the finite probe (NaN exactly where an entry is not finite) and
    the squared norm below which a column is rounding noise."""
    size = columns.shape[0]
    n_sets = sets.shape[0]
    for k in range(here):
        largest[k] = 0.0
        probe[k] = 0.0
        n = (start + k) // n_sets
        c = start + k - n * n_sets
        for i in range(size):
            for j in range(size):
                value = gamma[n, sets[c, i], j]
                probe[k] += value * 0.0
                largest[k] = max(largest[k], abs(value))
    for k in range(here):
        usable = probe[k] == 0.0 and largest[k] > 0.0
        divisor = largest[k] if usable else 1.0
        n = (start + k) // n_sets
        c = start + k - n * n_sets
        frobenius = 0.0
        for j in range(size):
            total = 0.0
            for i in range(size):
                value = gamma[n, sets[c, i], j] / divisor if usable else 0.0
                columns[j, i, k] = value
                total += value * value
            norms[j, k] = total
            frobenius += total
        negligible[k] = _EPS * _EPS * frobenius


@njit(cache=True, nogil=True, inline="always")
def _store_lanes(start, here, norms, largest, probe, out):
    """σ = ‖column‖·max|A| of each lane, sorted descending, into ``out`` (NaN for a non-finite matrix, 0 for 0)."""
    size = norms.shape[0]
    for k in range(here):
        for j in range(size):
            norms[j, k] = math.sqrt(norms[j, k]) * largest[k]
        for j in range(1, size):  # insertion sort, descending
            value = norms[j, k]
            m = j - 1
            while m >= 0 and norms[m, k] < value:
                norms[m + 1, k] = norms[m, k]
                m -= 1
            norms[m + 1, k] = value
        for j in range(size):
            out[start + k, j] = np.nan if probe[k] != 0.0 else (norms[j, k] if largest[k] > 0.0 else 0.0)


def _make_kernel(size: int):
    """The kernel for d × d matrices, d a compile-time constant (the loops over d in the sweeps unroll)."""
    SIZE = size  # noqa: N806 - a constant of the compiled kernel

    def kernel(gamma, sets, out):
        """σ of every Γ_S, the rows ``sets`` (C, d) of each Γ (N, r, d), into ``out`` (N·C, d), descending; NaN for
        a non-finite Γ_S, 0 for Γ_S = 0."""
        count = out.shape[0]
        columns = np.empty((SIZE, SIZE, LANES))  # columns[j, :, k]: column j of lane k's A / max|A|
        norms = np.empty((SIZE, LANES))  # their squared norms
        largest, probe, negligible = np.empty(LANES), np.empty(LANES), np.empty(LANES)
        for start in range(0, count, LANES):
            here = min(LANES, count - start)
            _load_lanes(gamma, sets, start, here, columns, norms, largest, probe, negligible)
            for _ in range(MAX_SWEEPS):
                rotations = 0
                for p in range(SIZE - 1):
                    for q in range(p + 1, SIZE):
                        for k in range(here):  # a trip count known only at run time: vectorised, not unrolled
                            alpha = norms[p, k]
                            beta = norms[q, k]
                            inner = 0.0
                            for i in range(SIZE):
                                inner += columns[p, i, k] * columns[q, i, k]
                            floor = negligible[k]
                            rotate = (alpha > floor) & (beta > floor) & (inner * inner > _EPS * _EPS * (alpha * beta))
                            zeta = (beta - alpha) / (2.0 * (inner if rotate else 1.0))
                            tangent = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                            tangent = tangent if rotate else 0.0
                            c = 1.0 / math.sqrt(1.0 + tangent * tangent)
                            s = c * tangent
                            rotations += 1 if rotate else 0
                            new_p = 0.0
                            new_q = 0.0
                            for i in range(SIZE):
                                x = columns[p, i, k]
                                y = columns[q, i, k]
                                rotated_p = c * x - s * y
                                rotated_q = s * x + c * y
                                columns[p, i, k] = rotated_p
                                columns[q, i, k] = rotated_q
                                new_p += rotated_p * rotated_p
                                new_q += rotated_q * rotated_q
                            norms[p, k] = new_p
                            norms[q, k] = new_q
                if rotations == 0:
                    break
            _store_lanes(start, here, norms, largest, probe, out)

    with kernel_cache():  # made at run time, after the import: cached with the others
        return njit(cache=True, nogil=True, error_model="numpy")(kernel)


_KERNELS: dict[int, Any] = {}
"""The kernel of each size d, made on first use."""


def _run(gamma: Array, sets: np.ndarray) -> Array:
    """The kernel of size d on Γ (N, r, d) and ``sets`` (C, d): the singular values (N·C, d)."""
    size = sets.shape[1]
    out = np.empty((gamma.shape[0] * sets.shape[0], size))
    if size not in _KERNELS:
        _KERNELS[size] = _make_kernel(size)
    if out.shape[0]:
        _KERNELS[size](gamma, sets, out)
    return out


def singular_values(matrices: Array) -> Array:
    """The singular values of each square matrix of ``matrices`` (..., d, d), descending, shape (..., d).

    The numbers of ``np.linalg.svd(matrices, compute_uv=False)`` to a few units of eps·σ_max (and often closer for
    small σ); NaN for a matrix with a non-finite entry, 0 for a zero matrix.
    """
    matrices = np.asarray(matrices, dtype=np.float64)
    if matrices.ndim < 2 or matrices.shape[-1] != matrices.shape[-2]:
        raise ValueError(f"singular_values takes square matrices (..., d, d); got shape {matrices.shape}")
    size = matrices.shape[-1]
    flat = np.ascontiguousarray(matrices.reshape((-1, size, size)))
    return set_singular_values(flat, np.arange(size)[None]).reshape(matrices.shape[:-1])


def set_singular_values(gamma: Array, sets: np.ndarray) -> Array:
    """The singular values of every primary set's Γ_S (the rows ``sets`` (C, d) of each Γ (N, r, d)), descending,
    shape (N, C, d): :func:`singular_values` of ``gamma[:, sets]``, without making that (N, C, d, d) copy."""
    gamma = np.ascontiguousarray(gamma, dtype=np.float64)  # read-only or not: both are warmed up
    sets = np.array(sets, dtype=np.int64)  # a writable copy (C × d), so that the kernel has one signature for it
    if gamma.ndim != 3 or sets.ndim != 2 or sets.shape[1] != gamma.shape[2]:
        raise ValueError(f"set_singular_values takes Γ (N, r, d) and sets (C, d); got shapes {gamma.shape} and {sets.shape}")
    if sets.size and not (0 <= sets.min() and sets.max() < gamma.shape[1]):
        raise ValueError(f"sets name rows outside 0 … {gamma.shape[1] - 1}: {sets.min()} … {sets.max()}")
    return _run(gamma, sets).reshape(gamma.shape[0], sets.shape[0], sets.shape[1])


@warm_up
def _compile_singular_values() -> None:
    for size in range(2, 7):  # every d of the built-in cases and the benchmark's shapes (d = 2: r's weights for p ≠ 1)
        gamma = np.eye(size + 1, size)[None]
        for example in (gamma, read_only(gamma)[0]):
            set_singular_values(example, np.arange(size)[None])
