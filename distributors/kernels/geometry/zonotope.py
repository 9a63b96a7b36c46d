"""Compiled facet normals of the wrench zonotope Z = {Γᵀτ : l ≤ τ ≤ u}, and the Farkas test that uses them.

Each candidate facet of Z is parallel to d − 1 rows of Γ (see :mod:`distributors.geometry.zonotope`).
Its unit normal is the null vector of those rows, found here by one
Householder QR of the d × (d − 1) matrix of the rows: the last column of Q
is orthogonal to every row, and ∏|R_kk| = √det(AAᵀ) is the norm of the rows'
generalised cross product, so the degeneracy test is the numpy reference's
(done on the rows divided by their largest entry, where the reference's
products can underflow).
One factorisation per set replaces that reference's d determinants, and
:func:`outside_compiled` checks each normal as soon as it has it, without
the (N, K, r) intermediates.

The sign of a normal is not the cross product's: every user takes both ±n.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from distributors.kernels.warmup import kernel_inputs, read_only, warm_up

DEGENERATE_VOLUME = 1e-12
"""A set of d − 1 rows whose volume √det(AAᵀ) is at most this times max|A|^(d−1) spans no facet (as in the reference)."""


@njit(cache=True, nogil=True, inline="always")
def _unit_normal(gamma, members, normal, reflectors, columns):
    """The unit null vector of rows ``members`` of Γ into ``normal``; False where the rows are (nearly) dependent."""
    task_dim = gamma.shape[1]
    rank = task_dim - 1
    scale = 0.0
    for k in range(rank):
        for j in range(task_dim):
            value = gamma[members[k], j]
            if abs(value) > scale or value != value:
                scale = abs(value) if value == value else np.nan
    if not (scale > 0.0 and scale < np.inf):  # zero, NaN or infinite rows span no facet
        return False
    for k in range(rank):  # rows of unit largest entry: the volume test is scale-free and cannot underflow
        for j in range(task_dim):
            columns[j, k] = gamma[members[k], j] / scale
    volume = 1.0
    for k in range(rank):
        norm = 0.0
        for i in range(k, task_dim):
            norm += columns[i, k] * columns[i, k]
        norm = np.sqrt(norm)
        alpha = -norm if columns[k, k] >= 0.0 else norm
        length = 0.0
        for i in range(task_dim):
            reflectors[k, i] = columns[i, k] if i > k else 0.0
        reflectors[k, k] = columns[k, k] - alpha
        for i in range(k, task_dim):
            length += reflectors[k, i] * reflectors[k, i]
        volume *= norm
        if length > 0.0:
            for j in range(k + 1, rank):
                dot = 0.0
                for i in range(k, task_dim):
                    dot += reflectors[k, i] * columns[i, j]
                factor = 2.0 * dot / length
                for i in range(k, task_dim):
                    columns[i, j] -= factor * reflectors[k, i]
        else:
            reflectors[k, k] = 0.0
    if not volume > DEGENERATE_VOLUME:
        return False
    for i in range(task_dim):
        normal[i] = 0.0
    normal[task_dim - 1] = 1.0
    for k in range(rank - 1, -1, -1):  # Q e_last = H_0 … H_{d-2} e_last
        length = 0.0
        dot = 0.0
        for i in range(k, task_dim):
            length += reflectors[k, i] * reflectors[k, i]
            dot += reflectors[k, i] * normal[i]
        if length > 0.0:
            factor = 2.0 * dot / length
            for i in range(k, task_dim):
                normal[i] -= factor * reflectors[k, i]
    return True


@njit(cache=True, nogil=True)
def _normals(gamma, sets, normals):
    count, _, task_dim = gamma.shape
    reflectors = np.empty((task_dim - 1, task_dim))
    columns = np.empty((task_dim, task_dim - 1))
    for n in range(count):
        for k in range(sets.shape[0]):
            if not _unit_normal(gamma[n], sets[k], normals[n, k], reflectors, columns):
                normals[n, k, :] = np.nan


@njit(cache=True, nogil=True)
def _outside(gamma, wrench, lower, upper, sets, rtol, proven):
    count, n_actuators, task_dim = gamma.shape
    reflectors = np.empty((task_dim - 1, task_dim))
    columns = np.empty((task_dim, task_dim - 1))
    normal = np.empty(task_dim)
    for n in range(count):
        proven[n] = False
        for k in range(sets.shape[0]):
            if not _unit_normal(gamma[n], sets[k], normal, reflectors, columns):
                continue
            demand = 0.0
            for j in range(task_dim):
                demand += normal[j] * wrench[n, j]
            support_plus = 0.0  # h_Z(+n) and h_Z(−n), and Σ max(|l|, |u|)·|g·n|
            support_minus = 0.0
            reach = 0.0
            for i in range(n_actuators):
                signal = 0.0
                for j in range(task_dim):
                    signal += gamma[n, i, j] * normal[j]
                if signal > 0.0:
                    support_plus += upper[n, i] * signal
                    support_minus += -lower[n, i] * signal
                elif signal < 0.0:
                    support_plus += lower[n, i] * signal
                    support_minus += -upper[n, i] * signal
                reach += abs(signal) * max(abs(lower[n, i]), abs(upper[n, i]))
            allowance = rtol * (abs(demand) + reach)
            if support_plus - demand < -allowance or support_minus + demand < -allowance:
                proven[n] = True
                break


@njit(cache=True, nogil=True)
def outside_instance(gamma, wrench, lower, upper, sets, rtol, space, proven):
    """:func:`outside_compiled` for one instance: Γ (r, d) of any layout (a transposed view among them), w (d,) and
    the limits (r,) copied into ``space`` (r·d + d + 2r floats, the caller's), ``proven`` (1,) the caller's too; so
    that a prepared call's certificate allocates nothing and makes no views in Python."""
    n_actuators, task_dim = gamma.shape
    at = n_actuators * task_dim
    stacked = space[:at].reshape((1, n_actuators, task_dim))
    load = space[at : at + task_dim].reshape((1, task_dim))
    low = space[at + task_dim : at + task_dim + n_actuators].reshape((1, n_actuators))
    high = space[at + task_dim + n_actuators : at + task_dim + 2 * n_actuators].reshape((1, n_actuators))
    for i in range(n_actuators):
        for j in range(task_dim):
            stacked[0, i, j] = gamma[i, j]
        low[0, i], high[0, i] = lower[i], upper[i]
    for j in range(task_dim):
        load[0, j] = wrench[j]
    _outside(stacked, load, low, high, sets, rtol, proven)
    return proven[0]


def facet_normals_compiled(gamma: np.ndarray, sets: np.ndarray) -> np.ndarray:
    """Unit normals (N, K, d) of the row sets ``sets`` (K, d − 1) of Γ (N, r, d); NaN for dependent rows."""
    gamma = np.ascontiguousarray(gamma, dtype=np.float64)
    normals = np.empty((gamma.shape[0], sets.shape[0], gamma.shape[2]))
    _normals(gamma, np.ascontiguousarray(sets, dtype=np.int64), normals)
    return normals


def outside_compiled(gamma: np.ndarray, wrench: np.ndarray, lower: np.ndarray, upper: np.ndarray, sets: np.ndarray, rtol: float):
    """Per instance, whether some facet normal ±n of the row sets proves w outside Z (h_Z(n) < nᵀw beyond round-off)."""
    proven = np.empty(gamma.shape[0], dtype=np.bool_)
    # read-only C-contiguous float64 whatever they were (a whole batch's views, a sub-batch's copies): one signature
    _outside(*kernel_inputs(gamma, wrench, lower, upper), np.ascontiguousarray(sets, dtype=np.int64), float(rtol), proven)
    return proven


@warm_up
def _compile_zonotope() -> None:
    gamma = np.array([[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]]])
    sets = np.array([[0, 1], [0, 2], [1, 3]], dtype=np.int64)
    wrench, lower, upper = np.array([[1.0, 2.0, 3.0]]), np.zeros((1, 4)), np.ones((1, 4))
    for data in ((gamma, wrench, lower, upper), read_only(gamma, wrench, lower, upper)):
        facet_normals_compiled(data[0], sets)
        outside_compiled(*data, sets, 1e-9)
    space, proven = np.zeros(4 * 3 + 3 + 8), np.zeros(1, dtype=np.bool_)
    single = (gamma[0], wrench[0], lower[0], upper[0])
    for matrix in (gamma[0], np.ascontiguousarray(gamma[0].T).T):  # Γ as given, and the limits QP's view of (Γ/a)ᵀ
        outside_instance(matrix, *single[1:], sets, 1e-9, space, proven)
